"""The bag room: the recorder node (:mod:`.recorder`), reading a bag back into a trajectory
(:mod:`.reader`, fast through :mod:`.mcap_index` and :mod:`.mcap_summary`), and
``binform bag info`` (:mod:`.info`)."""
