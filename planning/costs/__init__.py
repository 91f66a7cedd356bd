"""The four planning costs of paper §4.1 (eqs. 9–14), vectorised over m candidates × H points.

One module per cost; ``cost_matrix`` evaluates all four on a map stack and normalises them so that
the weights of eq. 15 compare like with like; ``total_cost`` is f = w·J with w/Σw.
"""

from planning.costs.cost_config import (
                                        CostConfig,
                                        CostInputError,
                                        DeviationCostConfig,
                                        HeightCostConfig,
                                        NormalisationConfig,
)
from planning.costs.cost_matrix import (
                                        COST_NAMES,
                                        CostLayers,
                                        CostReport,
                                        checked_layers,
                                        cost_matrix,
                                        evaluate_costs,
                                        total_cost,
)

__all__ = [
    "COST_NAMES", "CostConfig", "CostInputError", "CostLayers", "CostReport", "DeviationCostConfig",
    "HeightCostConfig", "NormalisationConfig", "checked_layers", "cost_matrix", "evaluate_costs", "total_cost",
]
