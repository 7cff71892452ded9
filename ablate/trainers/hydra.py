"""The Hydra adapter: a run directory with ``.hydra/config.yaml``, ``hydra.yaml``, ``overrides.yaml``.

Read: ``.hydra/config.yaml`` (the composed config, every default and override applied) as
the config tree, and the ``hydra`` node of ``.hydra/hydra.yaml`` under ``hydra`` (Hydra keeps
it out of the app's config, so the key cannot collide). ``overrides.yaml`` (the command
line's task overrides) goes to ``provenance.extra.overrides``, Hydra's version
(``hydra.runtime.version``) to ``provenance.versions``.

Interpolations are left as written: Hydra dumps ``${...}`` unresolved and ablate compares
the strings, so a run whose interpolation resolves differently (``${oc.env:VAR}``, a
``${now:...}``) is not told apart, and two configs that resolve alike but are written
differently are. Resolved values are printed by ``python app.py --cfg job --resolve``.

Ignored (locations and labels, shown by ``diff`` with these reasons): ``IGNORED``.
Seed: a top-level ``seed``, else the shallowest field named ``seed`` of the app's config.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.trainers.base import ForeignDump, IgnoredField
from ablate.trainers.common import dump_sha256, find_seed, require_mapping
from ablate.trainers.dump_yaml import load_dump_yaml

OUTPUT_SUBDIR = ".hydra"

IGNORED: tuple[IgnoredField, ...] = (
    IgnoredField("hydra.run", "where a single run writes (hydra.run.dir): a location"),
    IgnoredField("hydra.sweep", "where a multirun writes (hydra.sweep.dir, subdir): a location"),
    IgnoredField("hydra.output_subdir", "where Hydra writes its own files: a location"),
    IgnoredField(
        "hydra.runtime",
        "where and with which Hydra the job ran (output_dir, cwd, config sources, group "
        "choices restated by the config); Hydra's version is in provenance",
    ),
    IgnoredField("hydra.job.name", "the job's label (the script's name by default)"),
    IgnoredField("hydra.job.id", "a multirun job's id: a label"),
    IgnoredField("hydra.job.num", "a multirun job's index: a label"),
    IgnoredField(
        "hydra.job.override_dirname",
        "the overrides restated as a directory name; the config holds their values",
    ),
    IgnoredField(
        "hydra.overrides",
        "the command line's overrides restated (listed in provenance); the config holds "
        "their values",
    ),
    IgnoredField("hydra.mode", "how the job was launched (RUN or MULTIRUN), not what it ran"),
)


class HydraAdapter:
    kind = "hydra"

    def detect(self, run_dir: Path) -> bool:
        return (Path(run_dir) / OUTPUT_SUBDIR / "config.yaml").is_file()

    def read(self, run_dir: Path) -> ForeignDump:
        root = Path(run_dir)
        sub = root / OUTPUT_SUBDIR
        config_file = sub / "config.yaml"
        if not config_file.is_file():
            raise UserError(
                f"has no {OUTPUT_SUBDIR}/config.yaml; a Hydra run directory holds the "
                "composed config there",
                file=str(root),
            )
        config = dict(
            require_mapping(load_dump_yaml(config_file), file=config_file, what="Hydra config")
        )
        read = [config_file]
        seed_path = find_seed(config)
        provenance: dict[str, Any] = {}
        hydra_file = sub / "hydra.yaml"
        ignored: tuple[IgnoredField, ...] = ()
        if hydra_file.is_file():
            node = require_mapping(load_dump_yaml(hydra_file), file=hydra_file, what="Hydra config")
            hydra = require_mapping(node.get("hydra"), file=hydra_file, what="hydra node")
            if "hydra" in config:
                raise UserError(
                    "has a top-level 'hydra' key, which Hydra reserves for its own node",
                    file=str(config_file),
                )
            config["hydra"] = hydra
            read.append(hydra_file)
            runtime = hydra.get("runtime")
            version = runtime.get("version") if isinstance(runtime, dict) else None
            provenance["versions"] = {"hydra-core": None if version is None else str(version)}
            ignored = tuple(i for i in IGNORED if _present(hydra, i.path))
        overrides_file = sub / "overrides.yaml"
        if overrides_file.is_file():
            overrides = load_dump_yaml(overrides_file) or []
            if not isinstance(overrides, list) or not all(isinstance(o, str) for o in overrides):
                raise UserError(
                    "is not a list of override strings (key=value)", file=str(overrides_file)
                )
            provenance["overrides"] = overrides
            read.append(overrides_file)
        provenance["dump_sha256"] = dump_sha256(root, read)
        return ForeignDump(
            kind=self.kind,
            config=config,
            seed_path=seed_path,
            ignored=ignored,
            provenance=provenance,
        )


def _present(hydra: dict[str, Any], path: str) -> bool:
    node: Any = {"hydra": hydra}
    for part in path.split("."):
        if not isinstance(node, dict) or part not in node:
            return False
        node = node[part]
    return True


ADAPTER = HydraAdapter()
