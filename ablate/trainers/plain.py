"""The plain adapter: one YAML or JSON config file, for every trainer without an adapter.

Read: the file itself (YAML with no Python tag at all, or JSON), as the config tree.
Seed: a top-level ``seed``, else the shallowest field named ``seed``. Ignored: nothing
(the adapter cannot know which of an unknown trainer's fields are locations; pass them to
``ablate diff --ignore``). ``ablate diff a.yaml b.json`` compares two such files.
"""

from __future__ import annotations

from pathlib import Path

from ablate.errors import UserError
from ablate.spec.loading import read_json_file
from ablate.trainers.base import ForeignDump
from ablate.trainers.common import dump_sha256, find_seed, require_mapping
from ablate.trainers.dump_yaml import MAX_DUMP_BYTES, load_dump_yaml

SUFFIXES = (".yaml", ".yml", ".json")


class PlainAdapter:
    kind = "plain"

    def detect(self, run_dir: Path) -> bool:
        path = Path(run_dir)
        return path.is_file() and path.suffix in SUFFIXES

    def read(self, run_dir: Path) -> ForeignDump:
        path = Path(run_dir)
        if not path.is_file() or path.suffix not in SUFFIXES:
            raise UserError(
                f"is not a config file; the plain adapter reads one {', '.join(SUFFIXES)} file",
                file=str(path),
            )
        if path.suffix == ".json":
            data = read_json_file(path, what="config file", limit=MAX_DUMP_BYTES)
        else:
            data = load_dump_yaml(path, what="config file")
        config = require_mapping(data, file=path, what="config file")
        return ForeignDump(
            kind=self.kind,
            config=config,
            seed_path=find_seed(config),
            provenance={"dump_sha256": dump_sha256(path.parent, [path])},
        )


ADAPTER = PlainAdapter()
