"""The functions ``pickle`` calls to rebuild ``ltl_irl`` objects from their byte forms.

Each class's ``__reduce__`` names one of these with the object's versioned byte form (the
model's arrays, the formula, the demonstrations and the settings as they are), so that an
object unpickled in another process (``multiprocessing``, Ray, Dask) gives the same
results bit for bit. A byte form of another ``ltl_irl`` version raises ``TaskError``.
"""

from ltl_irl._native import Dfa, LearnResult, Mdp, Task


def mdp(data: bytes) -> Mdp:
    return Mdp._from_bytes(data)


def task(data: bytes) -> Task:
    return Task._from_bytes(data)


def dfa(data: bytes) -> Dfa:
    return Dfa._from_bytes(data)


def learn_result(data: bytes) -> LearnResult:
    return LearnResult._from_bytes(data)
