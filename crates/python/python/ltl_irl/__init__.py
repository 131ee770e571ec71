"""Learning from demonstrations with co-safe LTL side information.

Wen, Papusha and Topcu, "Learning from Demonstrations with High-Level Side Information"
(IJCAI 2017), over the ``ltl-irl`` Rust crates: ``Dfa`` (LTL → DFA), ``Mdp`` (sparse
labelled MDPs from arrays, gymnasium or model files), ``Task`` (learning in Cases 1–3,
J_mle and J_side, ȳ of a policy). Long calls release the GIL, so threads run in parallel.

Example
-------
>>> import ltl_irl
>>> task = ltl_irl.Task.load("fixtures/paper/task.ron")
>>> result = task.learn(case=3, mu=0.1)
>>> result.theta, result.satisfaction["mean"]
"""

from ltl_irl import experts
from ltl_irl._native import (
    Dfa,
    Evaluation,
    FormulaError,
    LearnResult,
    Mdp,
    ProductInfo,
    SolverError,
    Task,
    TaskError,
)

__all__ = [
    "Dfa",
    "Evaluation",
    "FormulaError",
    "LearnResult",
    "Mdp",
    "ProductInfo",
    "SolverError",
    "Task",
    "TaskError",
]
