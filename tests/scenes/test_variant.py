"""Mitsuba's variant choice: LLVM from the install alone, and a clean fallback without it.

Each case runs in a fresh interpreter, because drjit reads ``DRJIT_LIBLLVM_PATH`` once,
when it is first imported.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap


def _run(code: str, env_drop: tuple[str, ...] = ()) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in env_drop}
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, env=env, timeout=300
    )


def test_llvm_variant_renders_after_the_install_alone():
    r = _run(
        """
        from avubench.scenes.variant import render_check, bundled_llvm
        import os
        variant, _ = render_check()
        print(variant, os.environ["DRJIT_LIBLLVM_PATH"] == str(bundled_llvm()))
        """,
        env_drop=("DRJIT_LIBLLVM_PATH", "AVUBENCH_VARIANT"),
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() in (["llvm_ad_rgb", "True"], ["cuda_ad_rgb", "True"])
    assert r.stderr == ""


def test_without_a_usable_llvm_it_falls_back_to_scalar_with_one_warning():
    r = _run(
        """
        import avubench.scenes.variant as v
        v.bundled_llvm = lambda: None
        variant, _ = v.render_check()
        print(variant)
        """,
        env_drop=("DRJIT_LIBLLVM_PATH", "AVUBENCH_VARIANT"),
    )
    assert r.returncode == 0, r.stderr
    if r.stdout.strip() == "cuda_ad_rgb":  # a GPU machine needs no LLVM
        return
    assert r.stdout.strip() == "scalar_rgb"
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("avubench: warning: no usable libLLVM")
    assert "falling back to scalar_rgb" in lines[0]


def test_a_forced_variant_is_used_and_a_bad_one_refused():
    r = _run(
        """
        from avubench.scenes.variant import choose_variant
        print(choose_variant("scalar_rgb"))
        try:
            choose_variant("nonsense_rgb")
        except ValueError as e:
            print(e)
        """,
    )
    assert r.returncode == 0, r.stderr
    first, second = r.stdout.splitlines()
    assert first == "scalar_rgb"
    assert second.startswith("Mitsuba variant 'nonsense_rgb' is not available; available: scalar_rgb")
