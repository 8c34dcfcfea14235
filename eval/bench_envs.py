"""``python -m eval.bench_envs``: the command's old name, kept for the docs that named it; runs
``python -m eval.tools.bench_envs`` (:mod:`eval.tools.bench_envs`).  Not an import path."""
if __name__ == "__main__":
    import runpy

    runpy.run_module("eval.tools.bench_envs", run_name="__main__", alter_sys=True)
