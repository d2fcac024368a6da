"""Candidate ranking models with a scikit-learn shape: ``fit`` / ``score`` / ``save`` / ``load``.

Input of every model, for N candidates from G cases:
  X      (N, D) float  geometric descriptors of each candidate (``scorer.features``)
  P      (N, K, C) float  local context points around each candidate, in the candidate's frame
         (may be None for descriptor-only models)
  groups (N,) int  case id of each candidate (candidates of one case are ranked against each other)
  dist   (N,) float  label: distance of the candidate to the reference pose (metres + yaw term);
         the best candidate of a case is the one with the smallest distance.
``score`` returns (N,) floats: higher = better.
"""
from __future__ import annotations

import io
import pickle
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gopi_geo.errors import GopiInputError


def _check(X, P, groups, dist=None):
    X = np.asarray(X, dtype=np.float32)
    if X.ndim != 2:
        raise GopiInputError("X", f"expected shape (N, D), got {X.shape}")
    n = len(X)
    if P is not None:
        P = np.asarray(P, dtype=np.float32)
        if P.ndim != 3 or len(P) != n:
            raise GopiInputError("P", f"expected shape ({n}, K, C), got {P.shape}")
    if groups is not None:
        groups = np.asarray(groups)
        if groups.shape != (n,):
            raise GopiInputError("groups", f"expected shape ({n},), got {groups.shape}")
    if dist is not None:
        dist = np.asarray(dist, dtype=np.float32)
        if dist.shape != (n,):
            raise GopiInputError("dist", f"expected shape ({n},), got {dist.shape}")
    return X, P, groups, dist


def _segments(groups: np.ndarray):
    """(order, starts, counts): ``order`` sorts the candidates by group; group k's candidates are
    order[starts[k]:starts[k] + counts[k]]."""
    order = np.argsort(groups, kind="stable")
    _, starts, counts = np.unique(groups[order], return_index=True, return_counts=True)
    return order, starts, counts


def _segment_max(x: np.ndarray, groups: np.ndarray):
    """Per-candidate group maximum (N,) and per-group argmax index (G,) of x (N,), vectorised."""
    order, starts, counts = _segments(groups)
    xs = x[order]
    mx = np.maximum.reduceat(xs, starts)
    seg = np.repeat(np.arange(len(starts)), counts)
    # first position in each segment holding its maximum
    hit = np.flatnonzero(xs >= mx[seg])
    first = hit[np.unique(seg[hit], return_index=True)[1]]
    out = np.empty(len(x))
    out[order] = mx[seg]
    return out, order[first]


def target_distribution(dist: np.ndarray, groups: np.ndarray, temperature: float) -> np.ndarray:
    """Per-case softmax of -dist / temperature: (N,) probabilities summing to 1 within each group."""
    z = -np.asarray(dist, np.float64) / temperature
    mx, _ = _segment_max(z, groups)
    e = np.exp(z - mx)
    _, inv = np.unique(groups, return_inverse=True)
    return e / np.bincount(inv, weights=e)[inv]


def top1_hit_rate(scores, dist, groups, tol: float = 1e-6) -> float:
    """Fraction of cases whose top-scored candidate is (one of) the nearest to the reference."""
    if len(scores) == 0:
        return float("nan")
    _, pick = _segment_max(np.asarray(scores, np.float64), groups)
    dmin, _ = _segment_max(-np.asarray(dist, np.float64), groups)
    return float(np.mean(dist[pick] <= -dmin[pick] + tol))


def mean_top1_distance(scores, dist, groups) -> float:
    """Mean over cases of the label distance of the top-scored candidate (lower is better)."""
    if len(scores) == 0:
        return float("nan")
    _, pick = _segment_max(np.asarray(scores, np.float64), groups)
    return float(np.mean(np.asarray(dist)[pick]))


# ----------------------------------------------------------------------------- neural scorer
def _build_net(d_in: int, c_in: int, hidden: int, use_points: bool, wide_from: int = 0):
    import torch
    from torch import nn

    class Net(nn.Module):
        def __init__(self):
            super().__init__()
            self.use_points = use_points
            self.desc = nn.Sequential(nn.Linear(d_in, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU())
            feat = hidden
            if use_points:
                self.point = nn.Sequential(nn.Linear(c_in, 32), nn.ReLU(), nn.Linear(32, 64), nn.ReLU())
                feat += 64
                if wide_from:
                    self.wide_point = nn.Sequential(nn.Linear(c_in, 32), nn.ReLU(), nn.Linear(32, 64), nn.ReLU())
                    feat += 64
            self.head = nn.Sequential(nn.Linear(feat, hidden), nn.ReLU(), nn.Linear(hidden, 1))

        def forward(self, x, p=None):
            h = self.desc(x)
            if self.use_points:
                # PointNet: shared per-point MLP, max-pool over the K points (empty slots are zeros);
                # with wide_from, rows from there on (the wide room context) get their own encoder
                if wide_from:
                    h = torch.cat([h, _pool(self.point, p[:, :wide_from]), _pool(self.wide_point, p[:, wide_from:])], dim=1)
                else:
                    h = torch.cat([h, _pool(self.point, p)], dim=1)
            return self.head(h).squeeze(1)

    def _pool(encoder, p):
        # the same numbers as encoder(p).max(dim=1), 3x faster on one core: the per-point MLP on a
        # 2-D (N * K, C) batch, and its last ReLU after the max (ReLU is monotone: they commute)
        n, k, c = p.shape
        return encoder[:-1](p.reshape(n * k, c)).reshape(n, k, -1).amax(dim=1).relu()

    torch.manual_seed(0)
    return Net()


@dataclass
class TrainHistory:
    """Per-epoch training loss and validation metrics."""

    train_loss: list = field(default_factory=list)
    val_loss: list = field(default_factory=list)
    val_top1_dist: list = field(default_factory=list)
    best_epoch: int = -1


class CandidateScorer:
    """A small torch network (descriptor MLP + PointNet over local points) trained with a listwise
    (ListNet) loss: within each case, the softmax of the scores is pulled towards the softmax of the
    negative distances to the reference, so the nearest candidate ranks first.

    ``wide_from`` > 0: the context rows from that index on (the wide room context, after the ``k``
    local rows) get a PointNet of their own instead of being pooled with the local rows.

    Configuration lives in the constructor; ``fit`` learns the weights and the descriptor
    standardisation; nothing is global.
    """

    def __init__(self, hidden: int = 128, use_points: bool = True, epochs: int = 40, lr: float = 2e-3,
                 weight_decay: float = 1e-4, groups_per_batch: int = 32, temperature: float = 0.1,
                 patience: int = 6, seed: int = 0, feature_names: tuple = (), wide_from: int = 0):
        self.hidden = hidden
        self.wide_from = wide_from
        self.use_points = use_points
        self.epochs = epochs
        self.lr = lr
        self.weight_decay = weight_decay
        self.groups_per_batch = groups_per_batch
        self.temperature = temperature
        self.patience = patience
        self.seed = seed
        self.feature_names = tuple(feature_names)
        self.net_ = None
        self.history_ = None

    # -- internals
    def _tensors(self, X, P):
        import torch

        x = torch.from_numpy(((X - self.mean_) / self.std_).astype(np.float32))
        p = torch.from_numpy(P) if (self.use_points and P is not None) else None
        return x, p

    def _listwise_loss(self, s, target, seg, n_seg):
        import torch

        # log-softmax within each segment (case), done with scatter ops so all cases run in one batch
        mx = torch.full((n_seg,), -1e30).scatter_reduce(0, seg, s, reduce="amax", include_self=True)
        e = torch.exp(s - mx[seg])
        z = torch.zeros(n_seg).index_add(0, seg, e)
        logp = s - mx[seg] - torch.log(z[seg])
        return -(target * logp).sum() / n_seg

    def _epoch_loss(self, X, P, groups, dist, train: bool, rng, opt=None):
        import torch

        srt, starts, counts = _segments(groups)
        uniq = np.arange(len(starts))
        if train:
            uniq = rng.permutation(uniq)
        tgt_all = target_distribution(dist, groups, self.temperature).astype(np.float32)
        total, n = 0.0, 0
        for b in range(0, len(uniq), self.groups_per_batch):
            gb = uniq[b:b + self.groups_per_batch]
            idx = np.concatenate([srt[starts[g]:starts[g] + counts[g]] for g in gb])
            seg = torch.from_numpy(np.repeat(np.arange(len(gb)), counts[gb]))
            x, p = self._tensors(X[idx], None if P is None else P[idx])
            tgt = torch.from_numpy(tgt_all[idx])
            with torch.set_grad_enabled(train):
                loss = self._listwise_loss(self.net_(x, p), tgt, seg, len(gb))
                if train:
                    opt.zero_grad()
                    loss.backward()
                    opt.step()
            total += float(loss.detach()) * len(gb)
            n += len(gb)
        return total / max(n, 1)

    # -- public API
    def fit(self, X, P, groups, dist, X_val=None, P_val=None, groups_val=None, dist_val=None, progress: bool = False):
        """Train on candidates of many cases; early-stop on the validation set's loss when given.

        Returns self; ``history_`` holds the per-epoch curves.
        """
        import copy

        import torch

        X, P, groups, dist = _check(X, P, groups, dist)
        if self.use_points and P is None:
            raise GopiInputError("P", "use_points=True needs local point sets")
        rng = np.random.default_rng(self.seed)
        torch.manual_seed(self.seed)
        self.mean_ = X.mean(0)
        self.std_ = X.std(0) + 1e-6
        if self.wide_from and (P is None or not 0 < self.wide_from < P.shape[1]):
            raise GopiInputError("P", f"wide_from={self.wide_from} needs context points with more rows than that")
        self.net_ = _build_net(X.shape[1], 0 if P is None else P.shape[2], self.hidden, self.use_points, self.wide_from)
        torch.manual_seed(self.seed)
        for m in self.net_.modules():
            if isinstance(m, torch.nn.Linear):
                m.reset_parameters()
        opt = torch.optim.AdamW(self.net_.parameters(), lr=self.lr, weight_decay=self.weight_decay)
        hist = TrainHistory()
        has_val = X_val is not None
        if has_val:
            X_val, P_val, groups_val, dist_val = _check(X_val, P_val, groups_val, dist_val)
        best, best_state, bad = np.inf, None, 0
        epochs = range(self.epochs)
        if progress:
            from tqdm import tqdm

            epochs = tqdm(epochs, desc="train scorer", unit="epoch")
        for ep in epochs:
            self.net_.train()
            hist.train_loss.append(self._epoch_loss(X, P, groups, dist, True, rng, opt))
            self.net_.eval()
            if has_val:
                vl = self._epoch_loss(X_val, P_val, groups_val, dist_val, False, rng)
                hist.val_loss.append(vl)
                hist.val_top1_dist.append(mean_top1_distance(self.score(X_val, P_val), dist_val, groups_val))
                crit = hist.val_loss[-1]
            else:
                crit = hist.train_loss[-1]
            if crit < best - 1e-5:
                best, best_state, bad, hist.best_epoch = crit, copy.deepcopy(self.net_.state_dict()), 0, ep
            else:
                bad += 1
                if bad >= self.patience:
                    break
        if best_state is not None:
            self.net_.load_state_dict(best_state)
        self.net_.eval()
        self.history_ = hist
        return self

    def score(self, X, P=None, groups=None) -> np.ndarray:
        """(N,) scores, higher = better (``groups`` is accepted for API symmetry and ignored)."""
        import torch

        if self.net_ is None:
            raise GopiInputError("CandidateScorer", "not fitted: call fit() or load() first")
        X, P, _, _ = _check(X, P, None)
        if X.shape[1] != len(self.mean_):
            raise GopiInputError("X", f"the model was fitted on {len(self.mean_)} feature columns, got {X.shape[1]}")
        with torch.no_grad():
            x, p = self._tensors(X, P)
            return self.net_(x, p).numpy().astype(np.float64)

    def loss(self, X, P, groups, dist) -> float:
        """Mean listwise loss over the cases (lower = better)."""
        X, P, groups, dist = _check(X, P, groups, dist)
        self.net_.eval()
        return self._epoch_loss(X, P, groups, dist, False, np.random.default_rng(0))

    def state(self) -> dict:
        """Config, standardisation and weights as one picklable dict (``from_state`` reads it)."""
        if self.net_ is None:
            raise GopiInputError("CandidateScorer", "not fitted: nothing to save")
        cfg = {k: getattr(self, k) for k in ("hidden", "use_points", "epochs", "lr", "weight_decay",
                                              "groups_per_batch", "temperature", "patience", "seed", "wide_from")}
        cfg["feature_names"] = list(self.feature_names)
        return {"kind": "CandidateScorer", "config": cfg, "mean": self.mean_, "std": self.std_,
                "d_in": int(len(self.mean_)), "c_in": int(self._c_in()), "state": self.net_.state_dict()}

    def save(self, path) -> None:
        """Write ``state()`` to one small file (torch format)."""
        import torch

        state = self.state()
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        torch.save(state, path)

    def _c_in(self) -> int:
        return self.net_.point[0].in_features if self.use_points else 0

    @classmethod
    def load(cls, path) -> "CandidateScorer":
        """Read a model written by ``save`` (no network, CPU)."""
        import torch

        path = Path(path)
        if not path.is_file():
            raise GopiInputError(str(path), "scorer weights file is missing")
        return cls.from_state(torch.load(path, map_location="cpu", weights_only=False), str(path))

    @classmethod
    def from_state(cls, blob, where: str = "state") -> "CandidateScorer":
        """The model of a ``state()`` dict (``where`` names its source in errors)."""
        if not isinstance(blob, dict) or blob.get("kind") != "CandidateScorer":
            raise GopiInputError(where, "not a CandidateScorer weights file")
        m = cls(**blob["config"])
        m.mean_, m.std_ = np.asarray(blob["mean"]), np.asarray(blob["std"])
        m.net_ = _build_net(blob["d_in"], blob["c_in"], m.hidden, m.use_points, m.wide_from)
        m.net_.load_state_dict(blob["state"])
        m.net_.eval()
        return m


# ----------------------------------------------------------------------------- gradient boosting
class GBRanker:
    """Baseline: scikit-learn gradient boosting on the descriptors only, regressing the per-case
    relevance exp(-dist / temperature) (a pointwise ranker)."""

    def __init__(self, max_iter: int = 300, learning_rate: float = 0.05, max_leaf_nodes: int = 31,
                 temperature: float = 0.1, seed: int = 0, feature_names: tuple = ()):
        self.max_iter = max_iter
        self.learning_rate = learning_rate
        self.max_leaf_nodes = max_leaf_nodes
        self.temperature = temperature
        self.seed = seed
        self.feature_names = tuple(feature_names)
        self.model_ = None

    def fit(self, X, P, groups, dist, X_val=None, P_val=None, groups_val=None, dist_val=None, progress: bool = False):
        """Fit on descriptors (P is ignored); early stopping on an internal 10% split."""
        from sklearn.ensemble import HistGradientBoostingRegressor

        X, _, groups, dist = _check(X, None, groups, dist)
        rel = np.exp(-dist / self.temperature)
        self.model_ = HistGradientBoostingRegressor(max_iter=self.max_iter, learning_rate=self.learning_rate,
                                                    max_leaf_nodes=self.max_leaf_nodes, early_stopping=True,
                                                    random_state=self.seed)
        self.model_.fit(X, rel)
        return self

    def score(self, X, P=None, groups=None) -> np.ndarray:
        if self.model_ is None:
            raise GopiInputError("GBRanker", "not fitted: call fit() or load() first")
        X, _, _, _ = _check(X, None, None)
        if X.shape[1] != self.model_.n_features_in_:
            raise GopiInputError("X", f"the model was fitted on {self.model_.n_features_in_} feature columns, got {X.shape[1]}")
        # one case's ~100 rows gain nothing from OpenMP threads, and on a busy machine their spin-waits
        # cost up to seconds (measured: 3 ms median, 0.9 s max per call with the default threads)
        if getattr(self, "_threads", None) is None:  # inspecting the loaded libraries is slow: once
            from threadpoolctl import ThreadpoolController

            self._threads = ThreadpoolController()
        with self._threads.limit(limits=1, user_api="openmp"):
            return self.model_.predict(X).astype(np.float64)

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k != "_threads"}  # process-local

    def state(self) -> dict:
        """The fitted model as one picklable dict (``from_state`` reads it)."""
        return {"kind": "GBRanker", "model": self}

    def save(self, path) -> None:
        """Write ``state()`` to one pickle file."""
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        buf = io.BytesIO()
        pickle.dump(self.state(), buf)
        Path(path).write_bytes(buf.getvalue())

    @classmethod
    def load(cls, path) -> "GBRanker":
        """Read a model written by ``save``."""
        path = Path(path)
        if not path.is_file():
            raise GopiInputError(str(path), "ranker file is missing")
        return cls.from_state(pickle.loads(path.read_bytes()), str(path))

    @classmethod
    def from_state(cls, blob, where: str = "state") -> "GBRanker":
        """The model of a ``state()`` dict (``where`` names its source in errors)."""
        if not isinstance(blob, dict) or blob.get("kind") != "GBRanker":
            raise GopiInputError(where, "not a GBRanker file")
        return blob["model"]
