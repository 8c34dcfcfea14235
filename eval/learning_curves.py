"""``python -m eval.learning_curves``: the command's old name, kept for the docs that named it; runs
``python -m eval.tools.learning_curves`` (:mod:`eval.tools.learning_curves`).  Not an import path."""
if __name__ == "__main__":
    import runpy

    runpy.run_module("eval.tools.learning_curves", run_name="__main__", alter_sys=True)
