"""freemotion.tasks"""
