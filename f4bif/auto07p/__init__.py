"""AUTO-07p as the reference: compile and run models, parse its output, and `export-auto` (the standard test
problems written for both codes are the test fixture tests/support/auto_problems.py)."""

from f4bif.auto07p.parser import AutoBranch, AutoOutput, AutoSolution, read_b, read_d, read_output, read_s
from f4bif.auto07p.runner import AutoNotFound, AutoRun, AutoRunError, AutoSession, auto_available

__all__ = ["AutoBranch", "AutoOutput", "AutoSolution", "read_b", "read_d", "read_output", "read_s",
           "AutoNotFound", "AutoRun", "AutoRunError", "AutoSession", "auto_available"]
# The aircraft export (needs f4bif.model): f4bif.auto07p.export.export_model / export_case / write_export.
