"""The bag room: the recorder node (:mod:`.recorder`), reading a bag back into a trajectory
(:mod:`.reader`: the raw messages by :mod:`.raw`, fast through :mod:`.mcap_index` and
:mod:`.mcap_summary`, decoded by :mod:`.decoding` and :mod:`.realtime_decoding`), which bag
a path names (:mod:`.locate`), ``binform bag info`` (:mod:`.info`), a run's checks of its
own bag (:mod:`.checks`) and ``binform bag recover`` (:mod:`.recover_command`,
:mod:`.recovery`)."""
