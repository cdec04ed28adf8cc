"""The paper's tasks and their evaluation: synthesis, style, human-scene interaction, stepping
stones (see docs/tasks.md).

``run_task(task, out=DIR, …)`` runs a task's cases with :func:`freemotion.generate` (resumable)
and writes ``DIR/table.md`` and ``DIR/table.json``; ``compare_runs(A, B, out)`` builds the
side-by-side videos and the offline voting page of the paper's user study.
"""

from freemotion.tasks.cases import TASKS, Case, TaskError, select
from freemotion.tasks.compare import CompareError, compare_runs
from freemotion.tasks.metrics import (
                                      SUCCESS_DISTANCE_M,
                                      contact_error,
                                      contact_metrics,
                                      stepping_metrics,
)
from freemotion.tasks.suite import run_task, task_cases

__all__ = ["TASKS", "Case", "CompareError", "SUCCESS_DISTANCE_M", "TaskError", "compare_runs",
           "contact_error", "contact_metrics", "run_task", "select", "stepping_metrics",
           "task_cases"]
