"""The search for the proposed controller's gains and funnels: the search space,
the objective and its constraints, the search and its report.
"""
