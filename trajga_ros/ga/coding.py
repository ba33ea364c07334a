"""
The genetic coding of Tian & Collins (2004): every real parameter an ``L``-bit gene (eq. 5).

A chromosome is the concatenation of its genes, most significant bit first. A gene is read as
plain binary or, optionally, as Gray code (neighbouring values then differ by one bit, so a
single mutation can always reach them).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.ga.config import GAConfig

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BitArray = NDArray[np.uint8]


def gray_to_binary(bits: ArrayLike) -> BitArray:
    """
    Convert Gray-coded bit strings to plain binary, along the last axis (most significant first).

    :param bits: 0/1 array, shape ``(..., L)``.
    """
    return np.bitwise_xor.accumulate(np.asarray(bits, dtype=np.uint8), axis=-1)


def gene_integers(bits: ArrayLike, bits_per_gene: int, gray_code: bool = False) -> IntArray:
    """
    Read the decimal value ``B`` of every gene (most significant bit first).

    :param bits: chromosomes, shape ``(n, genes * bits_per_gene)``.
    :return: integers in ``0 .. 2^L - 1``, shape ``(n, genes)``.
    """
    bits = np.asarray(bits, dtype=np.uint8)
    genes = bits.reshape(bits.shape[0], -1, bits_per_gene)
    if gray_code:
        genes = gray_to_binary(genes)
    weights = 1 << np.arange(bits_per_gene - 1, -1, -1, dtype=np.int64)
    return genes.astype(np.int64) @ weights


def decode(bits: ArrayLike, bits_per_gene: int, lower: ArrayLike, upper: ArrayLike,
           gray_code: bool = False) -> FloatArray:
    """
    Decode chromosomes into parameters, ``x = Min + B (Max - Min) / (2^L - 1)`` (eq. 5).

    :param bits: chromosomes, shape ``(n, genes * bits_per_gene)``.
    :param lower: ``Min`` of every gene, shape ``(genes,)``.
    :param upper: ``Max`` of every gene, shape ``(genes,)``.
    :return: parameters, shape ``(n, genes)``.
    """
    integers = gene_integers(bits, bits_per_gene, gray_code)
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    return lower + integers * ((upper - lower) / float((1 << bits_per_gene) - 1))


def encode(values: ArrayLike, bits_per_gene: int, lower: ArrayLike, upper: ArrayLike,
           gray_code: bool = False) -> BitArray:
    """
    Code parameters as chromosomes: the inverse of :func:`decode`, to the nearest gene value.

    Values outside ``[lower, upper]`` are coded as the nearest bound.

    :param values: parameters, shape ``(n, genes)``.
    :return: chromosomes, shape ``(n, genes * bits_per_gene)``, most significant bit first.
    """
    values = np.atleast_2d(np.asarray(values, dtype=float))
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    top = (1 << bits_per_gene) - 1
    span = np.where(upper > lower, upper - lower, 1.0)
    integers = np.clip(np.rint((values - lower) / span * top), 0, top).astype(np.int64)
    if gray_code:
        integers = integers ^ (integers >> 1)
    shifts = np.arange(bits_per_gene - 1, -1, -1, dtype=np.int64)
    genes = (integers[..., None] >> shifts) & 1
    return genes.reshape(values.shape[0], -1).astype(np.uint8)


def initial_population(rng: np.random.Generator, config: GAConfig, lower: FloatArray,
                       upper: FloatArray, seeds: ArrayLike | None) -> BitArray:
    """Draw the first generation: random bits, the seeds coded into its first rows."""
    n, length = config.population_size, lower.size * config.bits
    if length == 0:
        # Nothing to search (no interior point): the one candidate is evaluated once.
        n = 1
    population = rng.integers(0, 2, size=(n, length), dtype=np.uint8)
    if seeds is not None and length:
        coded = encode(np.asarray(seeds, dtype=float).reshape(-1, lower.size), config.bits,
                       lower, upper, config.gray_code)[:n]
        population[:len(coded)] = coded
    return population
