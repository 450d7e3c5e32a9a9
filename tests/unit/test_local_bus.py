"""The in-process bus of a container (binform_common.local_bus): what is posted is handed
over once to every receiver of its topic, in order, without nested calls, and a drain stops
when its condition holds or its time is up."""

from __future__ import annotations

import time

from binform_common.local_bus import DRAIN_CHECK_EVERY, LocalBus, control, step_input, stored_bytes


def test_every_receiver_of_a_topic_gets_each_message_once_in_order() -> None:
    bus, got = LocalBus(), []
    bus.receivers["/a"] += [
        step_input(lambda m: got.append(("first", m))),
        step_input(lambda m: got.append(("second", m)), convert=lambda m: m.upper()),
    ]
    bus.receivers["/b"].append(step_input(lambda m: got.append(("b", m))))
    bus.post_to(bus.receivers["/a"], "x")
    bus.post_to(bus.receivers["/b"], "y")
    bus.post_to(bus.receivers["/c"], "nobody listens")
    bus.post_to(bus.receivers["/a"], "z")
    assert bus.drain(lambda: False, time.monotonic() + 10) == 5
    assert got == [("first", "x"), ("second", "X"), ("b", "y"), ("first", "z"), ("second", "Z")]
    assert not bus.queue and bus.delivered == 5


def test_a_chain_of_nodes_is_a_queue_not_nested_calls() -> None:
    """Each delivery publishes the next message (as the loop's nodes do, step after step):
    every one is handed over from the drain itself, at the same call depth."""
    bus, depth, seen = LocalBus(), 0, []

    def relay(n: int) -> None:
        nonlocal depth
        depth += 1
        seen.append((n, depth))
        if n < 1000:
            bus.post_to(bus.receivers["/t"], n + 1)
        depth -= 1

    bus.receivers["/t"].append(step_input(relay))
    bus.post_to(bus.receivers["/t"], 0)
    bus.drain(lambda: False, time.monotonic() + 10)
    assert [n for n, _ in seen] == list(range(1001))
    assert {d for _, d in seen} == {1}


def test_a_drain_stops_when_done_or_when_its_time_is_up() -> None:
    bus, got = LocalBus(), []
    bus.receivers["/t"].append(step_input(got.append))
    for i in range(10 * DRAIN_CHECK_EVERY):
        bus.post_to(bus.receivers["/t"], i)
    # done after the 3rd: seen at the first look, after DRAIN_CHECK_EVERY deliveries
    assert bus.drain(lambda: len(got) >= 3, time.monotonic() + 10) == DRAIN_CHECK_EVERY
    assert bus.drain(lambda: False, time.monotonic() - 1) == DRAIN_CHECK_EVERY  # past due
    assert got == list(range(2 * DRAIN_CHECK_EVERY))
    assert len(bus.queue) == 10 * DRAIN_CHECK_EVERY - len(got)  # the rest still queued


def test_a_receiver_of_one_form_converts_only_the_other_form() -> None:
    """A raw subscription (a step input) gets bytes as posted and a message object
    converted; a typed one (control) the other way round; a publisher posts to its topic's
    list directly."""
    bus, got = LocalBus(), []
    bus.receivers["/t"] += [
        step_input(lambda m: got.append(("raw", m)), convert=lambda m: b"<%s>" % m),
        control(lambda m: got.append(("typed", m)), convert=lambda m: m.decode()),
    ]
    bus.post_to(bus.receivers["/t"], b"cdr")
    bus.post_to(
        bus.receivers["/t"], bytearray(b"object")
    )  # not bytes: the raw receiver converts it
    bus.drain(lambda: False, time.monotonic() + 10)
    assert got == [
        ("raw", b"cdr"),
        ("typed", "cdr"),
        ("raw", b"<object>"),
        ("typed", bytearray(b"object")),
    ]


def test_values_go_to_who_takes_them_and_are_encoded_once_for_the_others() -> None:
    """A publisher that sends values (Outlet.send): a step input that takes values gets them
    as sent, unencoded; every receiver of bytes gets the one encoding, made only if one
    needs it (and not again if the publisher made it already for DDS)."""
    bus, got, encoded = LocalBus(), [], []

    def encode(sec: int, nanosec: int, values: tuple[float, ...]) -> bytes:
        encoded.append(values)
        return b"%d.%d:%r" % (sec, nanosec, values)

    inputs = [step_input(got.append, lambda v: got.append(("values", v)))]
    bus.post_values(inputs, encode, (1, 2, (0.5,)))
    assert encoded == []  # nobody needed the bytes
    recorded = inputs + [step_input(got.append), step_input(got.append)]
    bus.post_values(recorded, encode, (3, 4, (1.5,)))
    bus.post_values(recorded, encode, (5, 6, (2.5,)), data=b"made for DDS")
    bus.drain(lambda: False, time.monotonic() + 10)
    assert encoded == [(1.5,)]  # once for the two receivers of bytes, never for the third
    assert got == [
        ("values", (1, 2, (0.5,))),
        ("values", (3, 4, (1.5,))),
        b"3.4:(1.5,)",
        b"3.4:(1.5,)",
        ("values", (5, 6, (2.5,))),
        b"made for DDS",
        b"made for DDS",
    ]


def test_a_receiver_that_stores_gets_the_bytes_when_posted_not_queued() -> None:
    """The recorder's hosted subscriptions (stored bytes: a list's append): handed the
    serialized message at once, in order, counted as delivered; the others still queued."""
    bus, stored, queued = LocalBus(), [], []
    receivers = [
        step_input(queued.append, queued.append),
        stored_bytes(stored.append, convert=str.encode),
    ]
    bus.post_values(receivers, lambda k: b"step %d" % k, (1,))
    bus.post_to(receivers, "two")  # a message object: serialized for the store
    bus.post_to(receivers, b"three")
    assert stored == [b"step 1", b"two", b"three"] and queued == []
    assert bus.delivered == 3 and len(bus.queue) == 3
    bus.drain(lambda: False, time.monotonic() + 10)
    assert queued == [(1,), "two", b"three"] and bus.delivered == 6


def test_the_bytes_made_for_hosted_receivers_are_handed_back_for_dds() -> None:
    """An Outlet that also publishes over DDS sends the bytes post_values made for a hosted
    receiver of bytes, not a second encoding; with no receiver of bytes nothing is made."""
    bus, encoded = LocalBus(), []

    def encode(k: int) -> bytes:
        encoded.append(k)
        return b"step %d" % k

    values_only = [step_input(lambda m: None, lambda v: None)]
    assert bus.post_values(values_only, encode, (1,)) is None and encoded == []
    with_store = values_only + [stored_bytes(lambda m: None)]
    assert bus.post_values(with_store, encode, (2,)) == b"step 2" and encoded == [2]
    assert bus.post_values(with_store, encode, (3,), data=b"made") == b"made"
    assert encoded == [2]
