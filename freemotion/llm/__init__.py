"""freemotion.llm"""
