"""``python -m eval.bench_executors``: the command's old name, kept for the docs that named it; runs
``python -m eval.tools.bench_executors`` (:mod:`eval.tools.bench_executors`).  Not an import path."""
if __name__ == "__main__":
    import runpy

    runpy.run_module("eval.tools.bench_executors", run_name="__main__", alter_sys=True)
