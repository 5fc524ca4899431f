"""study: virtual trainees at scale. ``headless`` runs one session of the graph's cores in
lockstep in one process (faster than real time); ``cohort`` plans N trainees × R runs ×
scenarios and turns their sessions into a table (JSON, CSV, Markdown) and matplotlib PNG
learning curves; ``cohort_cli`` is the ``cohort`` command (sessions headless, or through
``bringup`` with ``--engine graph``); ``soak`` turns the memory samples of sessions run
back to back (``bringup/soak_cli``, the ``soak`` command) into trends and a plot."""
