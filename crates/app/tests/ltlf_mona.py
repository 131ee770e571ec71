"""MONA's DFA of LTLf formulas through ltlf2dfa's encoding, for `ltlf_mona.rs`.

Reads one formula a line on stdin, in ltlf2dfa's syntax, and writes one JSON object a
line on stdout: the automaton MONA builds (`mona -q -u -w`, the flags of
`ltlf2dfa.ltlf2dfa.invoke_mona`) from ltlf2dfa's MONA program of the formula
(`ltlf2dfa.base.MonaProgram`, the program `LTLfFormula.to_dfa()` writes), as a complete
table over the 8 letters of {a, b, c}: letter l holds a when l & 1, b when l & 2, c when
l & 4.

    {"states": n, "initial": q, "accepting": [...], "delta": [[q_0, ..., q_7], ...]}

MONA's automaton reads a dummy letter first (from its state 0; ltlf2dfa's DOT drops
that state and starts at state 1): `initial` is the state after it, the state of the
empty trace, and each further letter is one position of the trace. `ltlf2dfa.to_dfa()`
is not called because it writes `automa.mona` into the installed package and renders
the guards through sympy; the MONA program and the flags are the same.

A line that fails is answered with {"error": "..."}. The first line of output, before
any formula, is {"mona": "<version line>", "ltlf2dfa": "<version>"}.
"""

import json
import os
import subprocess
import sys
import tempfile
from importlib.metadata import version

from ltlf2dfa.base import MonaProgram
from ltlf2dfa.parser.ltlf import LTLfParser

PROPS = ["a", "b", "c"]


def mona_version():
    out = subprocess.run(["mona", "--version"], capture_output=True, text=True)
    return (out.stdout.strip().splitlines() or ["?"])[0]


def parse_mona(text):
    """The automaton of `mona -w` output: variables, initial, accepting, transitions."""
    variables = None
    initial = None
    accepting = None
    trans = []
    seen_transitions = False
    for line in text.splitlines():
        if line.startswith("DFA for formula with free variables:"):
            variables = line.split(":", 1)[1].split()
        elif line.startswith("Initial state:"):
            initial = int(line.split(":", 1)[1])
        elif line.startswith("Accepting states:"):
            accepting = [int(x) for x in line.split(":", 1)[1].split()]
        elif line.startswith("Transitions:"):
            seen_transitions = True
        elif seen_transitions and line.startswith("State "):
            head, target = line.split("->")
            state, guard = head[len("State ") :].split(":")
            trans.append((int(state), guard.strip(), int(target.split()[1])))
    if variables is None or initial is None or accepting is None or not trans:
        raise ValueError("unexpected MONA output:\n" + text)
    return variables, initial, accepting, trans


def table(variables, initial, accepting, trans):
    n = 1 + max(max(s, t) for s, _, t in trans)
    index = []
    for v in variables:
        name = v.lower()
        if name not in PROPS:
            raise ValueError(f"unexpected MONA variable {v}")
        index.append(PROPS.index(name))
    delta = [[None] * 8 for _ in range(n)]
    for s, guard, t in trans:
        if len(guard) != len(variables):
            raise ValueError(f"guard {guard!r} over {variables}")
        for letter in range(8):
            ok = all(
                g == "X" or (g == "1") == bool(letter >> index[k] & 1)
                for k, g in enumerate(guard)
            )
            if ok:
                if delta[s][letter] is not None and delta[s][letter] != t:
                    raise ValueError(f"state {s}: two targets for letter {letter}")
                delta[s][letter] = t
    for s in range(n):
        if None in delta[s]:
            raise ValueError(f"state {s} is incomplete: {delta[s]}")
    # The dummy first letter: MONA's initial state goes to one state on every letter.
    after = set(delta[initial])
    if len(after) != 1:
        raise ValueError(f"MONA's initial state has several successors {after}")
    return {
        "states": n,
        "initial": after.pop(),
        "accepting": sorted(accepting),
        "delta": delta,
    }


def main():
    parser = LTLfParser()
    print(json.dumps({"mona": mona_version(), "ltlf2dfa": version("ltlf2dfa")}), flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "automa.mona")
        for line in sys.stdin:
            text = line.strip()
            if not text:
                continue
            try:
                program = MonaProgram(parser(text)).mona_program()
                with open(path, "w", encoding="utf-8") as f:
                    f.write(program)
                out = subprocess.run(
                    ["mona", "-q", "-u", "-w", path],
                    capture_output=True,
                    text=True,
                    timeout=60,
                )
                if out.returncode != 0:
                    raise ValueError(f"mona exited with {out.returncode}: {out.stderr}")
                answer = table(*parse_mona(out.stdout))
            except Exception as e:  # reported to the test, which fails on it
                answer = {"error": f"{type(e).__name__}: {e}"}
            print(json.dumps(answer), flush=True)


if __name__ == "__main__":
    main()
