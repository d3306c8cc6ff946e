"""A run as data: the run folder (:mod:`.result`), what is measured from it (:mod:`.metrics`) and the CSV number format."""
