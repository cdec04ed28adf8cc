"""freemotion.physics"""
