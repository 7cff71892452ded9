"""The evaluation protocol's identity: a hash over every number of ``config.evaluation``.

No heavy imports: the report checks protocol hashes without mujoco or torch.
"""

from __future__ import annotations

import hashlib
from typing import Any

from ablate.spec.record import canonical_json
from ablate.spec.schema import EvalProtocol

EVAL_SCHEMA_VERSION = 1


def protocol_dict(protocol: EvalProtocol | dict[str, Any]) -> dict[str, Any]:
    if isinstance(protocol, EvalProtocol):
        return protocol.model_dump(mode="json")
    return EvalProtocol.model_validate(protocol).model_dump(mode="json")


def protocol_hash(protocol: EvalProtocol | dict[str, Any]) -> str:
    """sha256 hex of the canonical JSON (sorted keys, exact floats) of the protocol."""
    return hashlib.sha256(canonical_json(protocol_dict(protocol)).encode("utf-8")).hexdigest()
