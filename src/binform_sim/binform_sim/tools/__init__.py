"""The tools room: the ros2 CLI's everyday verbs rebuilt on rclpy, for a live run
(``binform topic``/``node``, :mod:`.graph`) and for a recorded one (``binform bag play``,
:mod:`.bag_play`)."""
