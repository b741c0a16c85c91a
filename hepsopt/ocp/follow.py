"""A solve that follows its neighbour's: every NLP started from the neighbour's NLP of the same mesh.

A sweep's neighbouring points solve the same sequence of NLPs (the first mesh, the refinement passes, the
homotopy's last step) on meshes of the same shape and nearly the same breaks. A :class:`StartBook` keeps
the NLPs one solve ran; the neighbour's solve, which runs its own sequence as a cold solve does (its own
envelope law, scales, first mesh and refinement), starts each of its NLPs from the book's NLP of the same
shape and regularisation weight whose breaks are within :data:`FOLLOW_BREAKS` of its own, with that one's
variables (in SI, rescaled to this NLP's scales) and multipliers: IPOPT's warm start. An NLP with no such
match starts as a cold solve's does. So the meshes still follow this point's own solutions, and where the
neighbour's NLP starts in the basin of this point's, the answer is the cold solve's (issue 30: measured
within 1.3e-8 s on a chain of `paper_transition` angles, in half the IPOPT iterations).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .multiphase import NLPResult, Transcription

__all__ = ["FOLLOW_BREAKS", "StartBook"]

#: how far (a fraction of its phase) an interval break may be from the neighbour's for an NLP to start from the
#: neighbour's solution: 0.1 started `paper_transition` at 9.25 deg from 9 deg across a move of the slip's jump and
#: ended 2.7e-3 s from the cold answer, 0.02 kept every answer of that chain within 1.3e-8 s
FOLLOW_BREAKS = 0.02


def _key(tr: Transcription) -> tuple:
    """What two NLPs must share for one to start the other: the mesh shape, the NLP's size (a twin with the winding
    temperature has the same shape) and the regularisation weight."""
    return Transcription.shape(tr.meshes), tr.n_variables, tr.n_constraints, tr.regularization


def _breaks(tr: Transcription) -> np.ndarray:
    return np.concatenate([m.breaks for m in tr.meshes])


class StartBook:
    """The NLPs one solve ran (:meth:`record`), and the starts they give a neighbour's (:meth:`start`)."""

    def __init__(self, neighbour: StartBook | None = None):
        """``neighbour``: the book of the solve to follow (None: a book that only records)."""
        self.neighbour = neighbour
        self._entries: list[tuple[tuple, np.ndarray, np.ndarray, NLPResult]] = []
        #: how many NLPs of this solve started from the neighbour's, and how many it ran
        self.followed = 0
        self.solved = 0

    def record(self, tr: Transcription, result: NLPResult) -> None:
        """Keep a solved NLP (a failed one is no start for anyone)."""
        self.solved += 1
        if result.success:
            self._entries.append((_key(tr), _breaks(tr), tr._w_scale(), result))

    def start(self, tr: Transcription) -> NLPResult | None:
        """The neighbour's solution to start ``tr`` from (its variables rescaled to ``tr``'s scales, its
        multipliers), or None: no neighbour, or none of its NLPs has ``tr``'s shape and weight with every break
        within :data:`FOLLOW_BREAKS`. The nearest by breaks wins; the later one among equals."""
        if self.neighbour is None:
            return None
        key, breaks = _key(tr), _breaks(tr)
        best: tuple[float, NLPResult, np.ndarray] | None = None
        for k, b, scale, res in self.neighbour._entries:
            if k == key:
                gap = float(np.max(np.abs(b - breaks)))
                if gap < FOLLOW_BREAKS and (best is None or gap <= best[0]):
                    best = (gap, res, scale)
        if best is None:
            return None
        _, res, scale = best
        return dataclasses.replace(res, w=np.clip(res.w * scale / tr._w_scale(), tr.lbw, tr.ubw))
