"""Per-run inputs of a campaign, drawn in the parent process before any run starts.

Every number is a pure function of (master seed, run id, dispersion path):

* each (run, dispersion) pair has its own stream, ``SeedSequence(seed, spawn_key=(run_id,
  crc32(path)))``, and a draw takes exactly one uniform from it: the top 53 bits of the first
  64-bit word of its state (``generate_state``; building a full Generator would cost 50 % more
  for the one number used), which the distribution's inverse CDF turns into the perturbation.
  The words of a whole chunk are computed at once (:func:`seed_sequence_words`: SeedSequence's
  hash transcribed onto uint32 arrays, 40 times faster than one SeedSequence per pair). The values
  therefore do not depend on the number of workers, on scheduling, on chunking, on ``--runs``
  subsets or resumes, nor on which other dispersions the campaign has (common random numbers for
  sensitivity comparisons);
* Latin hypercube sampling (``sampling = "lhs"``) stratifies runs ``1..runs-1`` of the *whole*
  campaign: dispersion ``path`` puts run ``k`` in stratum ``perm[k - 1]`` of a permutation drawn
  from its own stream ``SeedSequence(seed, spawn_key=(crc32(path),))`` (one-element key, so it is
  never a per-run stream), and the run's uniform places it inside the stratum. An LHS draw depends
  on the campaign's run count as well (a Latin hypercube is a property of the whole set), but still
  on nothing about how the runs are executed;
* a grid (``sampling = "grid"``, a parameter sweep: :mod:`bellerophon.studies.sweep`) draws
  nothing: run ``k >= 1`` flies grid point ``k - 1``, counted row-major over the axes (the last
  axis varies fastest, :func:`grid_indices`), each axis holding its own list of values;
* run 0 is the undispersed nominal: its inputs are the vehicle file's values.

The runner draws one chunk of runs at a time, so memory does not grow with the campaign; the values
are the same as in one draw of every run. A Latin hypercube's permutations (one per dispersion,
``runs - 1`` strata each) are computed once and kept, as int32, which is why an LHS campaign is
capped at :data:`LHS_MAX_RUNS` runs (4 MB per dispersion at the cap).
"""
from __future__ import annotations

import functools
import zlib

import numpy as np
import pandas as pd

#: 2**-53: uniforms are placed at the centres of 2**53 equal cells, strictly inside (0, 1)
_ULP = 2.0 ** -53
#: most runs of a campaign with ``sampling = "lhs"``
LHS_MAX_RUNS = 1_000_000


def path_key(path):
    """The 32-bit key of a dispersion path: ``zlib.crc32(path.encode())``."""
    return zlib.crc32(path.encode())


_HASH_INIT_A, _HASH_MULT_A = np.uint32(0x43B0D7E5), np.uint32(0x931E8875)
_HASH_INIT_B, _HASH_MULT_B = np.uint32(0x8B51F9DD), np.uint32(0x58F38DED)
_MIX_MULT_L, _MIX_MULT_R = np.uint32(0xCA01F9DD), np.uint32(0x4973F715)
_POOL_WORDS = 4
_SHIFT = np.uint32(16)


def seed_sequence_words(seed, run_ids, keys):
    """``SeedSequence(seed, spawn_key=(run_id, key)).generate_state(1, np.uint64)[0]`` for every
    run id and key (both in 0 .. 2**32 - 1), as a uint64 array of shape (runs, keys).

    NumPy's algorithm (``numpy/random/bit_generator.pyx``; stream-stable, NEP 19) on arrays: the
    entropy words (the seed's 32-bit words, padded with zeros to the 4-word pool, then the run id
    and the key) are hashed into the pool, the pool words are mixed with each other and with the
    words beyond the pool, and two output words are hashed out of the pool, the first the low half.
    """
    run, key = np.asarray(run_ids, dtype=np.uint32)[:, None], np.asarray(keys, dtype=np.uint32)[None, :]
    shape = (run.shape[0], key.shape[1])
    seed_words, rest = [], int(seed)
    while True:
        seed_words.append(rest & 0xFFFFFFFF)
        rest >>= 32
        if not rest:
            break
    seed_words += [0] * (_POOL_WORDS - len(seed_words))
    entropy = ([np.full(shape, w, dtype=np.uint32) for w in seed_words]
               + [np.broadcast_to(run, shape), np.broadcast_to(key, shape)])
    hash_a = _HASH_INIT_A

    def hashmix(value):
        nonlocal hash_a
        value = value ^ hash_a
        hash_a = hash_a * _HASH_MULT_A
        value = value * hash_a
        return value ^ (value >> _SHIFT)

    def mix(x, y):
        out = _MIX_MULT_L * x - _MIX_MULT_R * y
        return out ^ (out >> _SHIFT)

    with np.errstate(over="ignore"):          # uint32 arithmetic wraps, as in the C original
        pool = [hashmix(entropy[i]) for i in range(_POOL_WORDS)]
        for src in range(_POOL_WORDS):
            for dst in range(_POOL_WORDS):
                if src != dst:
                    pool[dst] = mix(pool[dst], hashmix(pool[src]))
        for src in range(_POOL_WORDS, len(entropy)):
            for dst in range(_POOL_WORDS):
                pool[dst] = mix(pool[dst], hashmix(entropy[src]))
        out, hash_b = [], _HASH_INIT_B
        for word in pool[:2]:
            value = word ^ hash_b
            hash_b = hash_b * _HASH_MULT_B
            value = value * hash_b
            out.append(value ^ (value >> _SHIFT))
    return out[0].astype(np.uint64) | (out[1].astype(np.uint64) << np.uint64(32))


def uniform_table(seed, run_ids, paths):
    """The uniform in (0, 1) of every (run, path) pair, shape (runs, paths): the centre of the
    2**-53 cell given by the top 53 bits of the first word of the pair's stream
    (:func:`seed_sequence_words`); never exactly 0 or 1."""
    words = seed_sequence_words(seed, np.asarray(run_ids, dtype=np.int64), [path_key(p) for p in paths])
    return ((words >> np.uint64(11)).astype(np.float64) + 0.5) * _ULP


def uniforms(seed, run_ids, path):
    """One uniform in (0, 1) per run for ``path`` (:func:`uniform_table`)."""
    return uniform_table(seed, run_ids, [path])[:, 0]


@functools.lru_cache(maxsize=256)
def lhs_permutation(seed, path, n_strata):
    """Stratum of each dispersed run (run k -> element k - 1), from the path's own stream
    (read-only int32; computed once per (seed, path, n_strata))."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(path_key(path),)))
    perm = rng.permutation(n_strata).astype(np.int32)
    perm.setflags(write=False)
    return perm


def lhs_uniforms(seed, run_ids, path, runs, u=None):
    """Latin hypercube uniforms for ``run_ids`` (all >= 1) of a campaign of ``runs`` runs; ``u``:
    their uniforms for ``path`` if already drawn (:func:`uniforms`)."""
    n_strata = runs - 1
    perm = lhs_permutation(seed, path, n_strata)
    ids = np.asarray(run_ids, dtype=np.int64)
    return (perm[ids - 1] + (uniforms(seed, ids, path) if u is None else u)) / n_strata


def grid_indices(shape, run_ids):
    """Per-axis indices of the grid points flown by ``run_ids`` (all >= 1) on a grid of ``shape``:
    run k is point k - 1 in row-major (C) order. Returns a tuple of int64 arrays, one per axis."""
    ids = np.asarray(run_ids, dtype=np.int64)
    return np.unravel_index(ids - 1, tuple(int(n) for n in shape), order="C")


def draw_inputs(campaign, run_ids=None):
    """The inputs table: one row per run, one column per dispersion (file units).

    Parameters
    ----------
    campaign : Campaign
    run_ids : sequence of int, optional
        Runs to draw (default: all ``campaign.runs``; the runner passes one chunk at a time). A
        run's row is the same whichever subset it is drawn in.

    Returns
    -------
    pandas.DataFrame
        Indexed by ``run_id`` (int64, in the order given), columns ``campaign.columns`` (float64):
        the drawn values, or for a grid campaign the grid point's coordinates.
    """
    ids = np.arange(campaign.runs, dtype=np.int64) if run_ids is None else np.asarray(run_ids, dtype=np.int64)
    if ids.size and (ids.min() < 0 or ids.max() >= campaign.runs):
        raise ValueError(f"run ids must lie in 0..{campaign.runs - 1}")
    dispersed = ids != 0
    columns = {}
    if campaign.sampling == "grid" and dispersed.any():
        index = grid_indices([len(d.points) for d in campaign.dispersions], ids[dispersed])
    elif dispersed.any():
        table = uniform_table(campaign.seed, ids[dispersed], [d.path for d in campaign.dispersions])
    for axis, d in enumerate(campaign.dispersions):
        col = np.full(ids.shape, float(d.nominal))
        if dispersed.any() and campaign.sampling == "grid":     # the axes' own values (sweep.GridAxis)
            col[dispersed] = np.asarray(d.points, dtype=float)[index[axis]]
        elif dispersed.any():
            u = table[:, axis]
            if campaign.sampling == "lhs":
                u = lhs_uniforms(campaign.seed, ids[dispersed], d.path, campaign.runs, u)
            col[dispersed] = d.apply(d.perturbation(u))
        columns[d.column] = col
    frame = pd.DataFrame(columns, index=pd.Index(ids, name="run_id"))
    return frame.astype("float64") if len(frame.columns) else frame
