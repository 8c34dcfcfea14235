"""``python -m eval.paper_figures``: the command's old name, kept for the docs that named it; runs
``python -m eval.tools.paper_figures`` (:mod:`eval.tools.paper_figures`).  Not an import path."""
if __name__ == "__main__":
    import runpy

    runpy.run_module("eval.tools.paper_figures", run_name="__main__", alter_sys=True)
