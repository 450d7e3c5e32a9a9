"""Imperfect sensing and communication models of one edge: what the agents receive.

The paper's sensor gives s_k = sign(z~_k), sign(0) = +1, at every step (eq. b1). Each edge may
instead be given an :class:`EdgeModel`, a pipeline of small laws applied in this order at
step k to z~_k = z_k - z_k* (per axis unless said otherwise):

1. measurement noise: z^ = z~ + sigma n_k, n_k ~ N(0, I_p)                (:func:`noisy`)
2. quantizer, one of
   - ``sign``: sign(z^); inside a boundary band |z^| < epsilon the bit is arbitrary, the
     set-valued (Krasowskii) sign the paper's analysis allows: a fair coin (``random``) or
     the wrong sign -sign(z^) (``adversarial``)                          (:func:`band_sign`)
   - ``hysteresis``: the binary hysteretic quantizer of Ceragioli, De Persis and Frasca:
     +1 once z^ >= delta, -1 once z^ <= -delta, else the previous output (:func:`hysteresis_sign`)
   - ``dead_zone``: the ternary quantizer: 0 inside |z^| < delta, else sign(z^)
     (:func:`dead_zone_sign`)
3. event-triggered transmission: the edge's sample is sent only when it differs from the
   last one sent, or when ``heartbeat`` steps passed since then      (:func:`must_transmit`)
4. dropout: a sent sample is lost with probability q                  (:func:`dropped`)
5. transport delay: a sample sent at step j arrives at step j + d_j, d_j fixed or uniform in
   [d_min, d_max]; at step k the newest sample arriving then is delivered, one older than a
   sample already delivered is discarded                           (:func:`delivered`)

Step 0 always delivers its sample (the agents need a first value to hold); its delayed copy is
discarded when it arrives, as any sample not newer than one delivered, so each sample is
delivered (and counted by the communication cost) at most once. At a step where nothing is
delivered the edge's agents hold the last value they received
(:func:`binform_common.inputs.held_signs`).

Randomness: every random law of edge k draws from its own stream, derived from
(seed, k, law) with numpy's SeedSequence, once per step whether or not the draw is needed,
so a run is the same for a given seed whatever the placement or process count, and turning
one law on or off does not change another law's draws.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from binform_sensor.quantizer import binary_sign

Array = NDArray[np.float64]
Quantizer = Literal["sign", "hysteresis", "dead_zone"]
QUANTIZERS: tuple[Quantizer, ...] = ("sign", "hysteresis", "dead_zone")
BandChoice = Literal["random", "adversarial"]
BAND_CHOICES: tuple[BandChoice, ...] = ("random", "adversarial")
MAX_SEED = 2**63 - 1  # a ROS integer parameter is int64
# Stream numbers of the random laws (part of the seed derivation: do not renumber).
NOISE, BAND, DROPOUT, DELAY = 0, 1, 2, 3
_UNUSED: Array = np.zeros(0)  # the draw of a law that is off (never read)


@dataclass(frozen=True)
class EdgeModel:
    """The sensing and communication law of one edge (defaults: the ideal sign, every step)."""

    quantizer: Quantizer = "sign"
    delta: float = 0.0  # hysteresis / dead-zone threshold
    noise: float = 0.0  # sigma of the Gaussian noise on z~
    band: float = 0.0  # epsilon of the boundary band (quantizer sign only)
    band_choice: BandChoice = "random"
    dropout: float = 0.0  # q
    delay: tuple[int, int] = (0, 0)  # (d_min, d_max) in steps
    heartbeat: int = 0  # > 0: event-triggered, with at least one sample per heartbeat steps

    @property
    def ideal(self) -> bool:
        return self == EdgeModel()

    @property
    def random(self) -> bool:
        """Some law draws from the edge's random streams: noise, dropout, a random band's
        coin or a delay that varies (so the seed changes what is sensed)."""
        coin = bool(self.band) and self.band_choice == "random"
        return bool(self.noise or self.dropout or coin or self.delay[0] != self.delay[1])

    @property
    def may_send_zero(self) -> bool:
        """The dead zone's 0 can reach the agents."""
        return self.quantizer == "dead_zone"

    @property
    def may_hold(self) -> bool:
        """Some step may deliver nothing (dropped, suppressed or not yet arrived)."""
        return self.dropout > 0 or self.heartbeat > 0 or self.delay[1] > 0

    def describe(self) -> str:
        parts: list[str] = [self.quantizer]
        if self.quantizer != "sign":
            parts.append(f"delta={self.delta:g}")
        if self.noise:
            parts.append(f"noise={self.noise:g}")
        if self.band:
            parts.append(f"band={self.band:g} ({self.band_choice})")
        if self.heartbeat:
            parts.append(f"event-triggered (heartbeat {self.heartbeat})")
        if self.dropout:
            parts.append(f"dropout={self.dropout:g}")
        if self.delay != (0, 0):
            lo, hi = self.delay
            parts.append(f"delay={lo}" if lo == hi else f"delay={lo}..{hi}")
        return ", ".join(parts)


@dataclass(frozen=True)
class SensingConfig:
    """Every edge's model (edge k is ``edges[k - 1]``) and the seed of their random streams."""

    seed: int
    edges: tuple[EdgeModel, ...]


# -- the laws: pure functions ----------------------------------------------------------------
def noisy(z_error: Array, sigma: float, draw: Array) -> Array:
    """z^ = z~ + sigma n with n a standard normal draw (p,)."""
    return z_error + sigma * draw if sigma else z_error


def band_sign(z: Array, epsilon: float, choice: BandChoice, draw: Array) -> Array:
    """sign(z) outside |z| < epsilon; inside, an element of the Krasowskii sign [-1, 1]
    reduced to a bit: a fair coin from the uniform ``draw`` (p,) in [0, 1), or -sign(z)."""
    exact = binary_sign(z)
    if not epsilon:
        return exact
    arbitrary = np.where(draw < 0.5, -1.0, 1.0) if choice == "random" else -exact
    return np.where(np.abs(z) < epsilon, arbitrary, exact)


def hysteresis_sign(z: Array, memory: Array | None, delta: float) -> Array:
    """+1 where z >= delta, -1 where z <= -delta, else the previous output ``memory``
    (sign(z) at the first sample, when there is none)."""
    previous = binary_sign(z) if memory is None else memory
    return np.where(z >= delta, 1.0, np.where(z <= -delta, -1.0, previous))


def dead_zone_sign(z: Array, delta: float) -> Array:
    """The ternary quantizer: 0 where |z| < delta, else sign(z)."""
    return np.where(np.abs(z) < delta, 0.0, binary_sign(z))


def must_transmit(value: Array, last_sent: Array | None, since_sent: int, heartbeat: int) -> bool:
    """Event-triggered sending: on the first sample, on a change since the last sample sent,
    or after ``heartbeat`` steps without one; every step when ``heartbeat`` is 0."""
    if heartbeat <= 0 or last_sent is None:
        return True
    return since_sent >= heartbeat or bool((value != last_sent).any())


def dropped(q: float, draw: float) -> bool:
    """A sent sample is lost when the uniform ``draw`` in [0, 1) falls below q."""
    return draw < q


Pending = tuple[tuple[int, int, Array], ...]
"""The delay line: (arrival step, step measured, value) of every sample in transit, in order
of arrival (then of measurement)."""


def in_transit(line: Pending, arrival: int, k: int, value: Array) -> Pending:
    """The line with the sample measured at step k, arriving at step ``arrival``, added."""
    at = bisect.bisect_right(line, (arrival, k), key=lambda e: (e[0], e[1]))
    return (*line[:at], (arrival, k, value), *line[at:])


def delivered(line: Pending, k: int, newest: int) -> tuple[tuple[int, Array] | None, Pending]:
    """What arrives at step k: the newest sample arriving now (or late) that is newer than
    the newest delivered so far (measured at step ``newest``), as (step measured, value),
    and the line left in transit. An older sample is discarded."""
    if not line:
        return None, line
    count = 0
    while count < len(line) and line[count][0] <= k:
        count += 1
    arriving = [(j, v) for _, j, v in line[:count] if j > newest]
    return (max(arriving, key=lambda e: e[0]) if arriving else None), line[count:]


# -- one edge's state, stepped ---------------------------------------------------------------
@dataclass(frozen=True)
class EdgeState:
    """What edge k's sensor and channel remember between steps."""

    memory: Array | None = None  # the hysteresis output
    last_sent: Array | None = None
    since_sent: int = 0
    line: Pending = ()
    newest: int = -1  # the step whose sample was delivered last (-1: none yet)
    sent: int = 0  # samples sent (transmitted) so far
    received: int = 0  # samples delivered so far (what the communication cost counts)


def streams(seed: int, edge: int) -> tuple[np.random.Generator, ...]:
    """Edge ``edge``'s (1-based) independent random streams, one per random law."""
    return tuple(
        np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(edge, law))))
        for law in (NOISE, BAND, DROPOUT, DELAY)
    )


def quantize(model: EdgeModel, state: EdgeState, z: Array, band_draw: Array) -> Array:
    """Step 2 of the pipeline: the edge's quantizer."""
    if model.quantizer == "hysteresis":
        return hysteresis_sign(z, state.memory, model.delta)
    if model.quantizer == "dead_zone":
        return dead_zone_sign(z, model.delta)
    return band_sign(z, model.band, model.band_choice, band_draw)


@dataclass
class EdgeSensor:
    """Edge k's model with its state and random streams: :meth:`step` once per step."""

    model: EdgeModel
    seed: int
    edge: int
    state: EdgeState = field(default_factory=EdgeState)
    k: int = 0

    def __post_init__(self) -> None:
        self._noise, self._band, self._dropout, self._delay = streams(self.seed, self.edge)
        self._ideal = self.model.ideal

    def step(self, z_error: Array) -> Array | None:
        """The value delivered to the edge's agents at this step from z~ (p,), or None
        (nothing arrives: the agents hold their last value)."""
        m, s, k = self.model, self.state, self.k
        if self._ideal:  # the paper's sensor: a sample every step
            self.state = EdgeState(sent=s.sent + 1, received=s.received + 1, newest=k)
            self.k = k + 1
            return binary_sign(z_error)
        p = z_error.shape[0]
        noise_draw = np.asarray(self._noise.standard_normal(p)) if m.noise else _UNUSED
        coin = m.band and m.band_choice == "random"
        band_draw = np.asarray(self._band.random(p)) if coin else _UNUSED
        drop_draw = float(self._dropout.random()) if m.dropout else 1.0
        lo, hi = m.delay
        delay = int(self._delay.integers(lo, hi + 1)) if hi > lo else lo
        value = quantize(m, s, noisy(z_error, m.noise, noise_draw), band_draw)
        sent, line = s.sent, s.line
        last_sent, since = s.last_sent, s.since_sent + 1
        if must_transmit(value, s.last_sent, s.since_sent, m.heartbeat):
            sent, last_sent, since = sent + 1, value, 1
            if not dropped(m.dropout, drop_draw):
                line = in_transit(line, k + delay, k, value)
        arrival, line = delivered(line, k, s.newest)
        newest, received = s.newest, s.received
        out: Array | None = None
        if arrival is not None:
            newest, out = arrival
        elif k == 0:  # the agents' first value, out of band: its delayed copy is not new
            newest, out = 0, value
        if out is not None:
            received += 1
        self.state = EdgeState(
            memory=value if m.quantizer == "hysteresis" else None,
            last_sent=last_sent,
            since_sent=since,
            line=line,
            newest=newest,
            sent=sent,
            received=received,
        )
        self.k = k + 1
        return out


class Sensing:
    """Every edge's :class:`EdgeSensor`: the coarse sensor's (and the reference run's) law.
    The edges with the ideal model are quantized at once (sign(z~), a sample every step)."""

    def __init__(self, config: SensingConfig) -> None:
        self.edges = [
            EdgeSensor(model, config.seed, k) for k, model in enumerate(config.edges, start=1)
        ]
        self._ideal = [k for k, model in enumerate(config.edges) if model.ideal]
        self._other = [(k, e) for k, e in enumerate(self.edges) if not e.model.ideal]
        self.k = 0

    def step(self, z_error: Array) -> Array:
        """(M, p) delivered values from z~ (M, p); a row of NaN where nothing arrives."""
        out = np.full(z_error.shape, np.nan)
        if self._ideal:
            out[self._ideal] = binary_sign(z_error[self._ideal])
        for k, edge in self._other:
            value = edge.step(z_error[k])
            if value is not None:
                out[k] = value
        self.k += 1
        return out

    def counts(self) -> list[tuple[int, int]]:
        """(sent, delivered) samples of every edge so far."""
        return [
            (self.k, self.k) if e.model.ideal else (e.state.sent, e.state.received)
            for e in self.edges
        ]


def sensed(sensing: Sensing | None, z_error: Array) -> Array:
    """What the coarse sensor sends of every edge at one step (M, p) from the edge errors
    z~_k (quantizer.edge_errors): sign(z~_k) with the ideal sensor (eq. a8), else each edge's
    model applied to z~_k (NaN rows: nothing sent)."""
    if sensing is None:
        return binary_sign(z_error)
    return sensing.step(z_error)
