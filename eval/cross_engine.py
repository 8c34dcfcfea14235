"""``python -m eval.cross_engine``: the command's old name, kept for the docs that named it; runs
``python -m eval.tools.cross_engine`` (:mod:`eval.tools.cross_engine`).  Not an import path."""
if __name__ == "__main__":
    import runpy

    runpy.run_module("eval.tools.cross_engine", run_name="__main__", alter_sys=True)
