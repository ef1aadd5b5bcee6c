"""What the tags of a launched run cost per message (adrl/auth/tags.py), each measured alone, in us.

Shared by bench_distributed.py (beside the runs with and without authentication) and bench_hosts.py.
Ed25519 signatures (the alternative docs/design.md, "Keys per party", weighs) are measured when the
`cryptography` package is installed; adrl does not need it.
"""

from __future__ import annotations

import secrets
import timeit
from collections.abc import Callable

from adrl.auth import answer_tag_problem, cost_tag, cost_tag_problem, session_key, sign_state, state_tag_problem
from adrl.messages import Wire
from adrl.worlds.environment import StateObservation

IDS = ["x", "y"]


def _us(call: Callable[[], object], calls: int) -> float:
    return timeit.timeit(call, number=calls) / calls * 1e6


def message_costs(calls: int = 20000) -> dict[str, float]:
    """Per message, in us: the answer's tag (Python's hmac, and the compiled one the agents' usual step
    computes inside its one call) and its check; a two-agent state's two tags and one agent's check; a
    cost answer's tag and check; a session key."""
    import numpy as np

    from adrl.kernels.tag import hmac_sha256, key_pads

    wire, key, keys = Wire(), secrets.token_bytes(32), [secrets.token_bytes(32) for _ in IDS]
    obs = StateObservation(3, 40, (4, 5), -0.25, False, False, ())
    answer = wire.answer("x", obs, (1,), [], IDS, key)
    pads, body, out = key_pads(key), np.frombuffer(answer[:-36], np.uint8), np.zeros(32, np.uint8)
    state = wire.state(obs, ((1,), (-1,)), IDS, keys)
    untagged = wire.state(obs, ((1,), (-1,)), IDS, [b"", b""])
    question = ("x", secrets.token_bytes(16), 2, [0, 0, 3, 4], [1, 1, 5, 5], [1.414, float("inf")])
    tag = cost_tag(key, *question)
    costs = {
        "answer: tag (Python's hmac)": _us(lambda: wire.answer("x", obs, (1,), [], IDS, key), calls)
        - _us(lambda: wire.answer("x", obs, (1,), [], IDS), calls),
        "answer: tag (compiled, alone)": _us(lambda: hmac_sha256(pads, body, out), calls),
        "answer: check (environment)": _us(lambda: answer_tag_problem(key, answer), calls),
        "state: 2 tags (environment)": _us(lambda: sign_state(keys, untagged), calls),
        "state: check (one agent)": _us(lambda: state_tag_problem(keys[0], state, 0, 2), calls),
        "cost answer: tag (oracle)": _us(lambda: cost_tag(key, *question), calls),
        "cost answer: check (agent)": _us(lambda: cost_tag_problem(key, tag, *question), calls),
        "session key (once per agent and run)": _us(lambda: session_key(key, b"n" * 16, "s" * 32), calls),
    }
    costs.update(_signature_costs(answer, calls // 10))
    return costs


def _signature_costs(message: bytes, calls: int) -> dict[str, float]:
    try:
        from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey
    except ImportError:
        return {}
    private = Ed25519PrivateKey.generate()
    public, signature = private.public_key(), private.sign(message)
    return {"Ed25519 signature, for comparison: sign": _us(lambda: private.sign(message), calls),
            "Ed25519 signature, for comparison: verify": _us(lambda: public.verify(signature, message), calls)}


def print_costs(calls: int = 20000) -> None:
    for name, us in message_costs(calls).items():
        print(f"  {name}: {us:.1f} us")
