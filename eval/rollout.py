"""``python -m eval.rollout``: the command's old name, kept for the docs that named it; runs
``python -m eval.tools.estimate`` (:mod:`eval.tools.estimate`).  Not an import path."""
if __name__ == "__main__":
    import runpy

    runpy.run_module("eval.tools.estimate", run_name="__main__", alter_sys=True)
