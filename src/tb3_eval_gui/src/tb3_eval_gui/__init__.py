"""tb3_eval_gui: evaluation of tb3_drl.py run folders (metrics, statistics, Qt window, headless report)."""
__version__ = "0.1.0"
