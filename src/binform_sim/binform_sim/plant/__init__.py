"""The plant room: strictly passive agent dynamics with matched disturbances
(:mod:`.dynamics`), the plant simulator's parameters (:mod:`.config`) and its node
(:mod:`.node`, which also drives the lockstep loop and publishes /clock)."""
