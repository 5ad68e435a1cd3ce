"""One traverse height's roadmap for the whole arm's planner (:mod:`tpp.cspace.planner`): built on
first use on the layer's configuration-space map, searched for each pair of end configurations.

TPP's relaxed roadmap can lose a connection that the skeleton it was made from keeps (a crowded
map); after :meth:`RoadmapLayer.use_skeleton` a pair it does not join is searched on the
skeleton's own graph too (TPP*'s), the planner's last resort before "no path".
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tpp.core.graph import RoadmapGraph, connections, stride_mask
from tpp.core.plan import Method, Waypoints
from tpp.core.prm import prm_path
from tpp.core.roadmap import Edges, grid_edges, skeleton_roadmap, tpp_roadmap
from tpp.core.space import FreeSpace
from tpp.core.waypoints import shortcut
from tpp.cspace.search import SHORTCUT_WINDOW

__all__ = ["DEFAULT_ALPHA_3D", "RoadmapLayer"]

#: Default TPP relaxation on configuration-space maps (units of 0.01 rad).
DEFAULT_ALPHA_3D = 4.0


class RoadmapLayer:
    """One layer's roadmap, built on first use, searched for each pair of end configurations."""

    def __init__(
        self,
        space: FreeSpace,
        method: Method,
        alpha: float,
        seed: int,
        prm_samples: int,
        prm_radius_rad: float,
        exact_edges: bool = False,
        waypoints: Waypoints = Waypoints.SHORTCUT,
        roadmaps: dict[str, NDArray[np.bool_]] | None = None,
    ) -> None:
        """``roadmaps``: the roadmap and skeleton of ``space`` for this method and relaxation
        from another layer object, taken from there or filled in (they do not depend on how
        edges are proven)."""
        self.space = space
        self._roadmaps = {} if roadmaps is None else roadmaps
        self.exact_edges = exact_edges
        self.method = method
        self.alpha = alpha
        self.seed = seed
        self.prm = (prm_samples, prm_radius_rad)
        self.waypoints = waypoints
        self._roadmap: tuple[NDArray[np.bool_], NDArray[np.bool_]] | None = None
        self._edges: tuple[Edges, NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]
        self._graphs: dict[bytes, RoadmapGraph] = {}
        self._paths: dict[bytes, NDArray[np.float64] | None] = {}
        self._skeleton_edges: tuple[Edges, NDArray[np.float64], NDArray[np.bool_]] | None = None
        self._skeleton = False

    def use_skeleton(self) -> None:
        """From now on, a pair the roadmap does not join is searched on the skeleton too (TPP's
        fallback, :meth:`_skeleton_graph`); the pairs it did not join are searched again."""
        self._skeleton = self.method is Method.TPP
        self._paths = {key: path for key, path in self._paths.items() if path is not None}

    def _build(self) -> None:
        """The TPP (TPP*: skeleton) roadmap and its edges; PRM's layer builds TPP's with the
        default relaxation, for the class search."""
        if self._roadmap is not None:
            return
        space = self.space
        if not self._roadmaps:
            skeleton = skeleton_roadmap(space)
            alpha = self.alpha if self.method is Method.TPP else DEFAULT_ALPHA_3D
            roadmap = (
                skeleton
                if self.method is Method.TPP_STAR
                else tpp_roadmap(space, alpha, skeleton=skeleton)
            )
            self._roadmaps.update(roadmap=roadmap, skeleton=skeleton)
        roadmap, skeleton = self._roadmaps["roadmap"], self._roadmaps["skeleton"]
        self._roadmap = (roadmap, skeleton)
        edges, cells = grid_edges(roadmap, space, exact=self.exact_edges)
        xy = space.nodes(cells)
        lattice = stride_mask(cells, space.grid.cell)
        # Any roadmap node may take the ends' links (in the plane only the skeleton's, so that
        # the links do not depend on alpha): the nearest visible one is close.
        self._edges = (edges, xy, lattice, np.ones(cells.shape[0], dtype=bool))

    def _graph(self, qs: NDArray[np.float64], qg: NDArray[np.float64]) -> RoadmapGraph:
        """The layer's roadmap graph with ``qs`` and ``qg`` joined to it (edges built once)."""
        key = np.concatenate([qs, qg]).tobytes()
        if key not in self._graphs:
            self._build()
            edges, xy, lattice, on_anchor = self._edges
            links_s, links_g, direct = connections(qs, qg, xy, self.space, lattice, on_anchor)
            self._graphs[key] = RoadmapGraph(edges, xy, qs, qg, (links_s, links_g), direct)
        return self._graphs[key]

    def _skeleton_graph(self, qs: NDArray[np.float64], qg: NDArray[np.float64]) -> RoadmapGraph:
        """TPP's fallback on this layer: the skeleton's own graph (TPP*'s) joining ``qs`` and
        ``qg``, for a connection the relaxed roadmap lost."""
        self._build()
        assert self._roadmap is not None
        if self._skeleton_edges is None:
            skeleton = self._roadmap[1]
            edges, cells = grid_edges(skeleton, self.space, exact=self.exact_edges)
            lattice = stride_mask(cells, self.space.grid.cell)
            self._skeleton_edges = (edges, self.space.nodes(cells), lattice)
        edges, xy, lattice = self._skeleton_edges
        on_anchor = np.ones(xy.shape[0], dtype=bool)
        links_s, links_g, direct = connections(qs, qg, xy, self.space, lattice, on_anchor)
        return RoadmapGraph(edges, xy, qs, qg, (links_s, links_g), direct)

    def _ends_free(self, qs: NDArray[np.float64], qg: NDArray[np.float64]) -> bool:
        checker = self.space.checker
        return bool(checker.points_free(qs[None])[0] and checker.points_free(qg[None])[0])

    def search_graph(
        self, qs: NDArray[np.float64], qg: NDArray[np.float64]
    ) -> tuple[RoadmapGraph, NDArray[np.bool_]] | None:
        """The roadmap graph joining ``qs`` and ``qg`` and the map's skeleton, for the class
        search; None when an end is not free on this layer."""
        if not self._ends_free(qs, qg):
            return None
        graph = self._graph(qs, qg)
        assert self._roadmap is not None
        return graph, self._roadmap[1]

    def path(self, qs: NDArray[np.float64], qg: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """The planned traverse from ``qs`` to ``qg`` (None: no path), computed once."""
        key = np.concatenate([qs, qg]).tobytes()
        if key not in self._paths:
            self._paths[key] = self._plan(qs, qg)
        return self._paths[key]

    def skeleton_path(
        self, qs: NDArray[np.float64], qg: NDArray[np.float64]
    ) -> NDArray[np.float64] | None:
        """The traverse on the skeleton's own graph (TPP*'s), shortcut as :meth:`path` does;
        None when it joins nothing or for another method than TPP."""
        if self.method is not Method.TPP or not self._ends_free(qs, qg):
            return None
        key = b"skeleton" + np.concatenate([qs, qg]).tobytes()
        if key not in self._paths:
            raw = self._skeleton_graph(qs, qg).path()
            if raw is not None and self.waypoints is Waypoints.SHORTCUT:
                raw = shortcut(raw, self.space.checker, window=SHORTCUT_WINDOW)
            self._paths[key] = raw
        return self._paths[key]

    def _plan(self, qs: NDArray[np.float64], qg: NDArray[np.float64]) -> NDArray[np.float64] | None:
        space = self.space
        if not self._ends_free(qs, qg):
            return None
        if self.method is Method.PRM:
            rng = np.random.default_rng(self.seed)
            raw, _, _ = prm_path(space, qs, qg, rng, *self.prm)
        else:
            raw = self._graph(qs, qg).path()
            if raw is None and self._skeleton:
                raw = self._skeleton_graph(qs, qg).path()
        if raw is None or self.waypoints is Waypoints.RAW:
            return raw
        # No tightening: it cuts corners into more vertices, and the trajectory stops at each.
        return shortcut(raw, space.checker, window=SHORTCUT_WINDOW)
