"""freemotion.commands"""
