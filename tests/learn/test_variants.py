"""The variant registry as a user meets it: ``bvq train --list-variants`` leads with the recommended
variants, and no variant a doc's command trains has gone."""

from __future__ import annotations

import re
from pathlib import Path

from bvq.cli import main
from bvq.learn.variants import DEFAULT_VARIANT, RECOMMENDED, VARIANTS

DOCS = Path(__file__).resolve().parents[2] / "docs"


def _listing(runner) -> tuple[list[str], list[str]]:
    res = runner.invoke(main, ["train", "--list-variants"])
    assert res.exit_code == 0, res.output
    head, rest = res.output.split("\n\n", 1)
    title, *recommended = head.splitlines()
    assert title == "Recommended:"
    record_title, *record = rest.splitlines()
    assert record_title.startswith("The record of experiments")
    return recommended, record


def _name(line: str) -> str:
    return line.split(":", 1)[0].removesuffix(" (default)")


def test_the_listing_leads_with_the_recommended_ones_and_says_what_each_is_for(runner):
    recommended, record = _listing(runner)
    assert [_name(x) for x in recommended] == list(RECOMMENDED)
    assert _name(recommended[0]) == DEFAULT_VARIANT and recommended[0].startswith(f"{DEFAULT_VARIANT} (default): ")
    for line, use in zip(recommended, RECOMMENDED.values()):
        assert f" For {use}. " in line
    assert sorted(_name(x) for x in recommended + record) == sorted(VARIANTS)  # each once, under one heading


def _doc_variants(text: str) -> set[str]:
    """Every variant a doc's command trains: ``--variant X`` and the sweep command's positional names."""
    named = set(re.findall(r"--variant\s+([a-z][a-z0-9-]*)", text))
    for cmd in re.findall(r"python -m bvq\.experiments\.sweep ((?:[^\n]*\\\n)*[^\n]*)", text):
        words = iter(cmd.replace("\\\n", " ").split())
        for w in words:
            if w.startswith("--"):
                next(words)  # every sweep option takes a value
            else:
                named.add(w)
    return named


def test_every_variant_a_doc_trains_is_still_there():
    named = set().union(*(_doc_variants(doc.read_text()) for doc in DOCS.glob("*.md")))
    assert {"hybrid-veer", "paper", "hybrid-careful", "hybrid-energy", "curriculum"} <= named  # the docs were read
    assert named <= set(VARIANTS), f"docs train variants that are gone: {sorted(named - set(VARIANTS))}"


def test_a_gone_variant_is_seen():
    text = "```sh\npython -m bvq.experiments.sweep --episodes 5 --out runs/ paper \\\n    gone\n```\nbvq train --variant old\n"
    assert _doc_variants(text) == {"paper", "gone", "old"}
