"""freemotion.agents"""
