"""The one exception of the cost package."""


class CostInputError(ValueError):
    """A malformed input to the costs: candidate arrays of the wrong shape, a non-finite map layer, a
    route that is no polyline, weights that are negative, non-finite or all zero. Raised before any
    cost is computed; non-finite *candidate* values are not errors but rejected rows (see CostReport)."""
