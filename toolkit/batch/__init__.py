"""Batch runs: serial / process / Ray backends, a resumable dataset folder, batch statistics.

``run_batch`` streams each item's files and index line into a folder and resumes an
interrupted batch; ``run_parallel`` returns the results in memory, in item order.
"""

from toolkit.batch.backends import BACKENDS, Done, execute
from toolkit.batch.dataset import Dataset, DatasetError
from toolkit.batch.runner import Item, Outcome, make_items, run_batch, run_parallel, run_seeds
from toolkit.batch.summary import format_summary, percentiles, summarize, summary

__all__ = [
    "BACKENDS",
    "Dataset",
    "DatasetError",
    "Done",
    "Item",
    "Outcome",
    "execute",
    "format_summary",
    "make_items",
    "percentiles",
    "run_batch",
    "run_parallel",
    "run_seeds",
    "summarize",
    "summary",
]
