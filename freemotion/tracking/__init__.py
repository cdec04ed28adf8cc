"""freemotion.tracking"""
