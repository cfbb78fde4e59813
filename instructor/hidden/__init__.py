"""Hidden tests of the assignment edition: one module per chapter (``NN_<stem>.py``).

Each module has ``NOTEBOOK = "<stem>"`` (the notebook it grades) and ``ITEMS = [...]`` of
:class:`instructor.hidden.api.Item`. ``make grade`` (``tools/grade.py``) imports them in the grader's
own process only; a submission never sees them (README, "Grading").
"""
