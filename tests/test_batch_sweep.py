"""``phast eval --engine batch`` against ``--engine reference`` on a study's design: every
shipped tree with its scene, every baseline that can run there, every operator preset,
randomised scenes and drawn participants. Every row ran on the batch engine, and every column
but ``engine`` is the reference engine's (docs/design.md §17)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from phast.eval import EvalOptions, run_eval
from phast.eval.sweep import resolve_baselines
from phast.inputs.presets import PRESETS
from phast.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
BASELINES = ("direct", "direct6", "autoswitch", "blend", "auto", "sct")
ACTIVITIES = [
    (("pour.xml", "pour_paper.xml"), None, "default"),
    (("pour_any.xml",), "pour_any.toml", "random:3"),
    (("pour_choice.xml",), "pour_choice.toml", "random:3"),
    (("serve.xml",), "serve.toml", "default"),
]
"""Every shipped tree, with the scene it is written for (the default scene for the first two,
whose trees name one cup: randomised scenes have up to three; serving has no randomiser)
and the scenes it runs in."""


def _baselines(scene_file: str | None) -> list[str]:
    """The baselines that can run in the scene (the state machine pours into one ``cup``)."""
    scene = load_scene(ROOT / "activities" / scene_file) if scene_file else load_scene()
    world = scene.build_world()
    out = []
    for name, controller in resolve_baselines(list(BASELINES)):
        try:
            controller.bind(world)
        except ValueError:
            continue
        out.append(name)
    return out


def _key(row: dict[str, Any]) -> tuple[Any, ...]:
    return (row["controller"], row["participant"], row["scene"], row["trial"])


def test_the_activities_cover_every_shipped_tree():
    shipped = {p.name for p in (ROOT / "activities").glob("*.xml")}
    assert shipped == {t for trees, _, _ in ACTIVITIES for t in trees}


@pytest.mark.slow
@pytest.mark.parametrize(("trees", "scene_file", "scenes"), ACTIVITIES,
                         ids=[trees[0].removesuffix(".xml") for trees, _, _ in ACTIVITIES])
def test_a_study_on_the_batch_engine_has_the_reference_engines_rows(tmp_path, trees,
                                                                    scene_file, scenes):
    baselines = _baselines(scene_file)
    assert "direct" in baselines and "blend" in baselines
    common = dict(trees=[str(ROOT / "activities" / t) for t in trees], baselines=baselines,
                  operators=PRESETS.names(), trials=1, scenes=scenes, participants=2,
                  seed=7, workers=1, figures=False, progress=False,
                  scene=str(ROOT / "activities" / scene_file) if scene_file else None)
    n_scenes = 1 if scenes == "default" else int(scenes.split(":")[1])
    batch = run_eval(EvalOptions(out=tmp_path / "batch", engine="batch", **common))
    reference = run_eval(EvalOptions(out=tmp_path / "reference", engine="reference", **common))
    assert {r["engine"] for r in batch.rows} == {"batch"}, batch.fallbacks
    assert {r["engine"] for r in reference.rows} == {"reference"}
    assert len(batch.rows) == len(reference.rows) == \
        (len(trees) + len(baselines)) * len(PRESETS.names()) * n_scenes * 2
    want = {_key(r): r for r in reference.rows}
    differ = [f"{_key(r)}: " + ", ".join(f"{k} {want[_key(r)][k]!r} vs {r[k]!r}" for k in r
                                         if k != "engine" and r[k] != want[_key(r)][k])
              for r in batch.rows if any(r[k] != want[_key(r)][k] for k in r if k != "engine")]
    assert differ == []
