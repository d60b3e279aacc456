"""Order of the gallery: the newcomer's path first, anything new at the end."""

#: Examples in reading order; files not listed follow, alphabetically.
ORDER = [
    "plot_simulate_one_run.py",
    "plot_build_closed_loop.py",
    "plot_measured_road.py",
    "plot_compare_controllers.py",
    "plot_mass_sweep.py",
    "plot_verify_theorem1.py",
    "plot_check_claim_symbolically.py",
    "plot_comfort.py",
]


class ExampleOrder:
    """``within_subsection_order`` key of sphinx-gallery (by file name)."""

    def __init__(self, src_dir):
        self.src_dir = src_dir

    def __call__(self, filename):
        name = str(filename).rsplit("/", 1)[-1]
        return (ORDER.index(name), "") if name in ORDER else (len(ORDER), name)

    def __repr__(self):  # sphinx-gallery keys its cache on the repr
        return f"<{type(self).__name__}>"
