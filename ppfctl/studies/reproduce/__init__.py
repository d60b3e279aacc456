"""The reproduction of the paper's Sec. 4: its tables, the readings grid, the
figures and the report that sets them side by side with the paper.
"""
