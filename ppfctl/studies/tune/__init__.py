"""The search for the proposed controller's gains and funnels, or for any
controller's named parameters: the search space, the objective and its
constraints, the search and its report.
"""
