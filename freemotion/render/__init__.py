"""freemotion.render"""
