"""Type stubs of ``ltl_irl._native`` (re-exported by ``ltl_irl``)."""

from __future__ import annotations

import os
from typing import Any, Callable, Iterable, Literal, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

class FormulaError(ValueError):
    """A formula that does not parse, is not co-safe, or names propositions the model lacks."""

class TaskError(ValueError):
    """Bad input: a model, task file, demonstrations, settings, θ or policy that does not fit."""

class SolverError(RuntimeError):
    """A failed run: a solve that did not converge, or a construction over its budget."""

LabelSets = Sequence[Iterable[str]]
Index = Union[int, str]
Demonstration = Union[
    Sequence[Tuple[Index, Index]],
    Tuple[Sequence[Index], Sequence[Index]],
    Tuple[str, Sequence[Index], Sequence[Index]],
    Mapping[str, Any],
]

class Dfa:
    """The minimal complete DFA of a co-safe LTL formula (Spot's syntax)."""

    def __init__(
        self,
        formula: str,
        aps: Optional[LabelSets] = None,
        max_states: Optional[int] = None,
        max_table_entries: Optional[int] = None,
        semantics: Literal["co-safe", "ltlf"] = "co-safe",
    ) -> None: ...
    @property
    def aps(self) -> list[str]: ...
    @property
    def n_states(self) -> int: ...
    @property
    def states(self) -> list[str]: ...
    @property
    def initial(self) -> int: ...
    @property
    def accepting(self) -> list[int]: ...
    @property
    def rejecting(self) -> list[int]: ...
    @property
    def edges(self) -> list[tuple[int, int, str]]: ...
    def accepts(self, word: Sequence[Iterable[str]]) -> bool: ...
    def edges_as(self, guards: str = "sop") -> list[tuple[int, int, str]]: ...
    def to_hoa(self, guards: str = "sop") -> str: ...
    def to_dot(self, guards: str = "sop") -> str: ...
    def to_json(self, guards: str = "sop") -> str: ...

class Mdp:
    """A sparse labelled MDP with checked rows."""

    @staticmethod
    def from_arrays(
        transitions: Union[npt.ArrayLike, Sequence[Tuple[int, int, int, float]]],
        labels: LabelSets,
        actions: Optional[Sequence[str]] = None,
        terminal: Optional[Union[Sequence[int], npt.NDArray[np.bool_]]] = None,
        initial: Optional[Sequence[int]] = None,
        state_names: Optional[Sequence[str]] = None,
    ) -> Mdp: ...
    @staticmethod
    def from_gymnasium(env: Any, labels: Optional[Callable[[int], Iterable[str]]] = None) -> Mdp: ...
    @staticmethod
    def load(
        path: Union[str, os.PathLike[str]],
        legend: Optional[Mapping[str, Sequence[str]]] = None,
        terminal: Optional[Union[Sequence[str], str]] = None,
        slip: float = 0.0,
        keep_init: bool = False,
    ) -> Mdp: ...
    @property
    def n_states(self) -> int: ...
    @property
    def n_actions(self) -> int: ...
    @property
    def n_rows(self) -> int: ...
    @property
    def n_transitions(self) -> int: ...
    @property
    def actions(self) -> list[str]: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def aps(self) -> list[str]: ...
    @property
    def labels(self) -> list[list[str]]: ...
    @property
    def initial(self) -> npt.NDArray[np.int64]: ...
    @property
    def terminal(self) -> npt.NDArray[np.bool_]: ...
    def rows(
        self,
    ) -> tuple[
        npt.NDArray[np.int64], npt.NDArray[np.int64], npt.NDArray[np.int64], npt.NDArray[np.float64]
    ]: ...

class LearnResult:
    """The result of :meth:`Task.learn`."""

    @property
    def theta(self) -> npt.NDArray[np.float64]: ...
    @property
    def features(self) -> list[str]: ...
    @property
    def j_mle(self) -> float: ...
    @property
    def j(self) -> float: ...
    @property
    def mu(self) -> float: ...
    @property
    def policy_model(self) -> Literal["boltzmann", "maxent"]: ...
    @property
    def terminal(self) -> Literal["stop", "absorb"]: ...
    @property
    def case(self) -> int: ...
    @property
    def grad_norm(self) -> float: ...
    @property
    def iterations(self) -> int: ...
    @property
    def reason(self) -> str: ...
    @property
    def trace(self) -> list[dict[str, Any]]: ...
    @property
    def satisfaction(self) -> dict[str, Any]: ...
    @property
    def policy(self) -> npt.NDArray[np.float64]: ...
    @property
    def product_states(self) -> list[str]: ...
    def to_json(self) -> str: ...

class Evaluation:
    """ȳ of paper Eq. (5) under a policy, from :meth:`Task.evaluate`."""

    @property
    def y_bar(self) -> npt.NDArray[np.float64]: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def initial(self) -> npt.NDArray[np.int64]: ...
    @property
    def min(self) -> float: ...
    @property
    def mean(self) -> float: ...
    @property
    def residual(self) -> float: ...
    @property
    def policy(self) -> str: ...

class ProductInfo:
    """The product M × A_φ, from :meth:`Task.product`."""

    @property
    def n_states(self) -> int: ...
    @property
    def n_rows(self) -> int: ...
    @property
    def n_transitions(self) -> int: ...
    @property
    def mdp_states(self) -> int: ...
    @property
    def dfa_states(self) -> int: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def per_dfa_state(self) -> list[int]: ...
    @property
    def origin(self) -> npt.NDArray[np.int64]: ...
    @property
    def accepting(self) -> npt.NDArray[np.bool_]: ...
    @property
    def reach(self) -> npt.NDArray[np.bool_]: ...
    @property
    def initial(self) -> npt.NDArray[np.int64]: ...
    @property
    def dfa(self) -> Dfa: ...

class Task:
    """A model, a co-safe formula, demonstrations and learning settings."""

    def __init__(
        self,
        mdp: Mdp,
        formula: str,
        demonstrations: Sequence[Demonstration],
        initial: Optional[Sequence[Index]] = None,
        *,
        name: str = "ltl_irl.Task",
        semantics: Literal["co-safe", "ltlf"] = "co-safe",
        gamma: Optional[float] = None,
        mu: Optional[float] = None,
        g: Optional[Literal["sum", "mean", "soft-min", "log-sum"]] = None,
        tau: Optional[float] = None,
        eps: Optional[float] = None,
        gradient: Optional[Literal["exact", "paper"]] = None,
        policy_model: Optional[Literal["boltzmann", "maxent"]] = None,
        terminal: Optional[Literal["stop", "absorb"]] = None,
        optimizer: Optional[Literal["lbfgs", "gd", "gd-backtracking"]] = None,
        step: Optional[float] = None,
        seed: Optional[int] = None,
        max_iters: Optional[int] = None,
        grad_tol: Optional[float] = None,
        rel_tol: Optional[float] = None,
        lam: Optional[float] = None,
        features: Optional[Sequence[str]] = None,
    ) -> None: ...
    @staticmethod
    def load(path: Union[str, os.PathLike[str]]) -> Task: ...
    @property
    def name(self) -> str: ...
    @property
    def semantics(self) -> Literal["co-safe", "ltlf"]: ...
    @property
    def formula(self) -> str: ...
    @property
    def mdp(self) -> Mdp: ...
    @property
    def demonstrations(self) -> list[tuple[str, list[int], list[int]]]: ...
    @property
    def settings(self) -> dict[str, Any]: ...
    def with_demonstrations(self, demonstrations: Sequence[Demonstration]) -> Task: ...
    def learn(
        self,
        case: int = 3,
        *,
        mu: Optional[float] = None,
        optimizer: Optional[Literal["lbfgs", "gd", "gd-backtracking"]] = None,
        step: Optional[float] = None,
        gradient: Optional[Literal["exact", "paper"]] = None,
        policy_model: Optional[Literal["boltzmann", "maxent"]] = None,
        terminal: Optional[Literal["stop", "absorb"]] = None,
        features: Optional[Sequence[str]] = None,
        formula: Optional[str] = None,
        seed: Optional[int] = None,
        max_iters: Optional[int] = None,
        callback: Optional[Callable[[int, float, float], Optional[bool]]] = None,
    ) -> LearnResult: ...
    def objective(
        self,
        theta: npt.ArrayLike,
        case: int = 3,
        gradient: Optional[Literal["exact", "paper"]] = None,
        *,
        mu: Optional[float] = None,
        policy_model: Optional[Literal["boltzmann", "maxent"]] = None,
        terminal: Optional[Literal["stop", "absorb"]] = None,
        features: Optional[Sequence[str]] = None,
        formula: Optional[str] = None,
    ) -> tuple[float, float, npt.NDArray[np.float64]]: ...
    def evaluate(
        self,
        theta: Optional[npt.ArrayLike] = None,
        policy: Optional[Union[Literal["uniform", "optimal", "pessimal"], npt.NDArray[np.float64]]] = None,
        case: int = 3,
        *,
        features: Optional[Sequence[str]] = None,
        formula: Optional[str] = None,
        policy_model: Optional[Literal["boltzmann", "maxent"]] = None,
        terminal: Optional[Literal["stop", "absorb"]] = None,
    ) -> Evaluation: ...
    def product(self) -> ProductInfo: ...
