"""`python -m tb3_eval_gui ...` = the tb3_eval_gui command."""
import sys

from .cli import main

sys.exit(main())
