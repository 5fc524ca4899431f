"""reports: self-contained HTML pages of recorded sessions (one per bag) and of a cohort
(learning curves over many bags). Plain Python: inline SVG plots, no JavaScript, no
network. ``session_data`` gathers a bag's facts, ``svg`` draws, ``html`` lays out,
``report_cli`` is the ``report`` command."""
