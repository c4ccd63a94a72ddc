#!/usr/bin/python3
"""PyTorch peer of the C++ SCADANN adaptation-session timing benchmark (protocol "scadann-session").

Run it with Debian's interpreter and packages (python3-torch 1.13, python3-numpy): /usr/bin/python3.
For the benchmark, run it with
    LD_LIBRARY_PATH=/usr/lib/x86_64-linux-gnu/openblas-pthread
so that Debian's torch (built with BLAS_INFO=generic, i.e. linked against libblas.so.3) resolves BLAS to
OpenBLAS (pthread build). The BLAS libraries actually mapped into the process are read from /proc/self/maps
after the first matmul and reported in the JSON ("blas", "blas_libs"). Note: torch.set_num_threads() sets
torch's own OpenMP pool only; it does not resize OpenBLAS's pthread pool (which defaults to all cores). This
script therefore also calls openblas_set_num_threads(t) through ctypes on every mapped library that exports it,
and reports the resulting "blas_threads". Convolutions of the ConvNet go through oneDNN (MKL-DNN) when torch
has it ("mkldnn" in the JSON), not through BLAS; oneDNN uses torch's OpenMP pool.

OpenMP wait policy: with threads > 1 there are two pools on the cores, torch's libgomp pool and OpenBLAS's
pthread pool. libgomp's default (spin before sleeping) then starves the OpenBLAS threads: on a 2-core machine
the threads=2 tsd-dnn smoke test took 1.8 s in one run and 19.4 s in the next, against 0.7 s with
OMP_WAIT_POLICY=PASSIVE. The script therefore sets OMP_WAIT_POLICY=PASSIVE before torch is imported unless
the caller has set it (OMP_WAIT_POLICY=ACTIVE or any other value is left alone); the value is reported as
"omp_wait_policy".

Networks: the authors' architectures from bench/inference/torch_inference.py (weight-normed blocks, BatchNorm
eps 1e-3 / momentum 0.99, LeakyReLU 0.1, dropout 0.5, two heads), subclassed here to put a gradient-reversal
layer (forward identity, backward -lambda * grad, lambda = 1) between the features and the domain head.

Protocol, run once per thread count, every run starting from the same seeded initial model:
 0. (not timed) seeded random 10 % of the source held out as validation (not stratified; size ceil(0.1 N) as
    sklearn's train_test_split).
 S. (timed on its own, not in total_s) supervised training of a fresh copy of the initial model on the
    labelled source-train, ES epochs, fixed count: the same Adam and plateau scheduler; per epoch a shuffled
    permutation in batches of batch-dann, drop_last; per iteration zero_grad, train mode, CE(gesture, y),
    backward, step; after each epoch the source-validation CE steps the scheduler. The RNGs are reseeded after it,
    so the session below sees the same random streams with or without it.
 1. DANN, E1 epochs, fixed count (no early stopping), Adam(lr 0.002515 tsd-dnn / 0.001316 convnet,
    betas (0.5, 0.999), eps 1e-8), ReduceLROnPlateau(min, factor 0.2, patience 5, other defaults) stepped on the
    per-epoch source-validation CE (eval mode, one batch, no_grad). Each epoch: shuffled source-train and
    target index permutations, batches of batch-dann, drop_last on both, zip (epoch length = shorter). Per
    iteration: zero_grad; train mode; source forward; L_s = 0.5 CE(gesture, y) + 0.1 CE(domain, 0); backward;
    step; target forward (new weights); L_t = 0.025 CE(domain, 1); backward WITHOUT zeroing; step.
 2. Relabel: eval-mode softmax of the whole target in time order (batches of 512, no_grad), then the SCADANN
    stability heuristic (reference section 10) over the whole target as one sequence, look-back on, theta 0.65,
    W 30, L_same = L_trans 40, look-back 10, entropy jump 0.25 nats, in float64 NumPy/Python.
 3. Step 3, E3 epochs, same model, a FRESH Adam with the same lr and a fresh plateau scheduler. (The reference
    reloads the DANN checkpoint's Adam state, including a possibly reduced lr; for timing, a fresh optimiser is
    the same work.) Replay = source-train (labelled). Target = the kept pseudo-labelled windows, split seeded
    80/20 (validation size ceil(0.2 n)); batches of batch-step3, shuffled, drop_last, zip, epoch length =
    shorter. Per iteration: zero_grad; source forward, L_s = 0.5 CE(gesture, y) + 0.1 CE(domain, 0), backward,
    step; target forward, L_t = 0.5 CE(gesture, pseudo) + 0.05 CE(domain, 1), backward without zeroing, step.
    After each epoch: eval CE on the pseudo-label validation (one batch, no_grad), scheduler step.

Batches are gathered with index_select from whole-set tensors (no DataLoader), so Python data-loading overhead
is not part of the timing. Before each timed run one untimed warm-up iteration (both passes) runs on a
throw-away copy of the model; RNGs are reseeded afterwards, so every thread count sees the same random streams.

Output: one JSON line per thread count on stdout (timings from time.perf_counter):
  impl, torch, blas, arch, threads, n_source, n_target, kept, epochs_dann, epochs_step3, dann_s, relabel_s,
  step3_s, total_s, final_val_loss, supervised_s (phase S), and as extras relabel_infer_s, relabel_heuristic_s (the two parts of
  relabel_s), n_val_source, n_pseudo_train, n_pseudo_val, iters_dann, iters_step3, final_val_loss_dann,
  blas_libs, blas_threads, mkldnn, omp_wait_policy.

Usage:
  torch_scadann.py --source-x SX.npy --source-y SY.npy --target-x TX.npy --arch tsd-dnn|convnet [--classes 11]
                   [--epochs-dann 20] [--epochs-step3 20] [--epochs-supervised 20] [--batch-dann 128] [--batch-step3 64]
                   [--threads 1,2] [--seed 1] [--init DIR]
  torch_scadann.py --synthetic N_S N_T --arch ... [--n-inputs 385] [--save-synthetic DIR] [...]
                   (seeded random data instead of files, for a smoke test; DIR receives the data as .npy)
  torch_scadann.py --self-test    (heuristic vs /work/shared/fixtures/relabel; exit status 1 on a mismatch)
--init DIR: one .npy per state_dict key, named <key>.npy. Both this script's keys (features.N..., gesture.*,
domain.*) and the authors' keys (_network_TCN.B.conv1.* / _network.B.fully_connected_1.*, *.batch_norm1.*,
_output.*, _output_discriminator.*, as in shared/fixtures/models/*/init) are accepted; `.net.N.` aliases and
manifest files are ignored; num_batches_tracked may be absent.
"""
import os

# Must be set before libgomp is loaded (by torch): see "OpenMP wait policy" in the docstring.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import argparse  # noqa: E402
import bisect  # noqa: E402
import copy  # noqa: E402
import ctypes  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import re  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402
import torch.nn.functional as F  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "inference"))
from torch_inference import ConvNet, TsdDnn  # noqa: E402

FIXTURES = "/work/shared/fixtures/relabel"
LR = {"tsd-dnn": 0.002515, "convnet": 0.001316}
INFER_BATCH = 512


# ----------------------------------------------------------------------------------------------- networks
class GradReverse(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x, lambd):
        ctx.lambd = lambd
        return x.view_as(x)

    @staticmethod
    def backward(ctx, grad):
        return -ctx.lambd * grad, None


class ConvNetGRL(ConvNet):
    def forward(self, x):
        f = self.features(x).mean(dim=(2, 3))
        return self.gesture(f), self.domain(GradReverse.apply(f, 1.0))


class TsdDnnGRL(TsdDnn):
    def forward(self, x):
        f = self.features(x)
        return self.gesture(f), self.domain(GradReverse.apply(f, 1.0))


def build(arch, n_inputs, n_classes):
    return ConvNetGRL(n_classes) if arch == "convnet" else TsdDnnGRL(n_inputs, n_classes)


def native_key(key):
    """Maps an authors' state_dict key to this script's key (identity for native keys, None to ignore)."""
    if ".net." in key:
        return None
    m = re.fullmatch(r"_network(?:_TCN)?\.(\d+)\.(conv1|fully_connected_1|batch_norm1)\.(.+)", key)
    if m:
        return f"features.{4 * int(m.group(1)) + (1 if m.group(2) == 'batch_norm1' else 0)}.{m.group(3)}"
    m = re.fullmatch(r"_output(_discriminator)?\.(weight|bias)", key)
    if m:
        return f"{'domain' if m.group(1) else 'gesture'}.{m.group(2)}"
    return key


def load_init(model, folder):
    state = model.state_dict()
    loaded = {}
    for name in sorted(os.listdir(folder)):
        if not name.endswith(".npy"):
            continue
        key = native_key(name[:-4])
        if key is None:
            continue
        if key not in state:
            sys.exit(f"--init: {name}: no such key in the {type(model).__name__} state_dict")
        arr = torch.from_numpy(np.load(os.path.join(folder, name)))
        if key.endswith("num_batches_tracked"):
            arr = arr.reshape(()).to(torch.long)
        if tuple(arr.shape) != tuple(state[key].shape):
            sys.exit(f"--init: {name}: shape {tuple(arr.shape)}, network has {tuple(state[key].shape)}")
        loaded[key] = arr.to(state[key].dtype)
    missing = [k for k in state if k not in loaded and not k.endswith("num_batches_tracked")]
    if missing:
        sys.exit(f"--init: {folder} lacks {missing}")
    state.update(loaded)
    model.load_state_dict(state)


# ----------------------------------------------------------------------------------------------- heuristic
def _entropy(row):
    q = row / row.sum()
    nz = q[q > 0]
    return float(-(nz * np.log(nz)).sum())


def scadann_heuristic(probs, theta=0.65, W=30, L_same=40, L_trans=40, L_back=10, jump=0.25, look_back=True):
    """SCADANN pseudo-labelling heuristic (reference section 10), float64. Returns an int array of length N:
    the pseudo-label of each segment, -1 where the segment is removed."""
    p = np.asarray(probs, dtype=np.float64)
    n = p.shape[0]
    out = np.full(n, -1, dtype=np.int64)
    if n == 0:
        return out
    pred = p.argmax(axis=1)
    c = int(np.median(p[:min(W, n)], axis=0).argmax())
    kept_idx, kept_lab = [], []
    stable, s = True, 0
    for i in range(n):
        if stable and pred[i] != c:
            stable, s = False, i
        if not stable:
            if i - s + 1 >= W:  # buffer = p[s..i], last W of them
                m = np.median(p[i - W + 1:i + 1], axis=0)
                m = m / m.sum()
                g = int(m.argmax())
                if m[g] > theta:
                    stable, old, c = True, c, g
                    if (i - s) < (L_same if g == old else L_trans):
                        kept_idx.extend(range(s, i + 1))
                        kept_lab.extend([g] * (i + 1 - s))
                        if g != old and look_back:
                            lo = max(0, s - L_back)
                            h = [_entropy(p[t]) for t in range(lo, s)]
                            frm = lo
                            for k in range(len(h) - 1):
                                if h[k + 1] - h[k] > jump:
                                    frm = lo + k
                                    break
                            pos = bisect.bisect_left(kept_idx, frm)
                            if pos < len(kept_idx) and kept_idx[pos] < s:
                                for q in range(pos, min(pos + L_back, len(kept_idx))):
                                    kept_lab[q] = g
        else:
            kept_idx.append(i)
            kept_lab.append(int(pred[i]))
    if not stable and (n - s) < W * theta:
        g = int(np.median(p, axis=0).argmax())
        kept_idx.extend(range(s, n))
        kept_lab.extend([g] * (n - s))
    out[np.asarray(kept_idx, dtype=np.int64)] = np.asarray(kept_lab, dtype=np.int64)
    return out


def self_test():
    ok = True
    for name, theta in (("synth11", 0.65), ("synth7", 0.85), ("real11", 0.65)):
        probs = np.load(os.path.join(FIXTURES, f"{name}_probs.npy")).astype(np.float64)
        offs = np.load(os.path.join(FIXTURES, f"{name}_offsets.npy"))
        for lb, suffix in ((True, "lookback"), (False, "no_lookback")):
            want = np.load(os.path.join(FIXTURES, f"{name}_heuristic_{suffix}.npy")).astype(np.int64)
            n_seq = len(offs) - 1
            match = 0
            for a, b in zip(offs[:-1], offs[1:]):
                got = scadann_heuristic(probs[a:b], theta=theta, look_back=lb)
                match += bool(np.array_equal(got, want[a:b]))
            ok &= match == n_seq
            print(f"{name} theta={theta} {suffix}: {match}/{n_seq} sequences match")
    print("self-test:", "PASS" if ok else "FAIL")
    return 0 if ok else 1


# ----------------------------------------------------------------------------------------------- BLAS
def blas_info():
    torch.randn(64, 64) @ torch.randn(64, 64)  # make sure the BLAS is loaded
    with open("/proc/self/maps") as maps:
        paths = sorted({ln.split()[-1] for ln in maps if re.search(r"blas|lapack", ln.rsplit("/", 1)[-1])
                        and "/" in ln})
    joined = " ".join(paths)
    if "openblas-pthread" in joined:
        blas = "openblas-pthread"
    elif "openblas-openmp" in joined:
        blas = "openblas-openmp"
    elif "openblas" in joined:
        blas = "openblas"
    elif "/blas/libblas" in joined:
        blas = "reference-blas"
    elif "mkl" in joined:
        blas = "mkl"
    else:
        blas = "unknown"
    cfg = re.search(r"BLAS_INFO=(\w+)", torch.__config__.show())
    blas += f" (torch BLAS_INFO={cfg.group(1) if cfg else '?'})"
    setters = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
            setters.append((lib.openblas_set_num_threads, lib.openblas_get_num_threads))
        except (OSError, AttributeError):
            pass
    return blas, paths, setters


def set_threads(t, setters):
    torch.set_num_threads(t)
    got = []
    for set_fn, get_fn in setters:
        set_fn(ctypes.c_int(t))
        got.append(int(get_fn()))
    return got


# ----------------------------------------------------------------------------------------------- protocol
def split(n, frac, rng):
    """(train, val) index arrays, val = ceil(frac * n) random indices (sklearn train_test_split sizes)."""
    perm = rng.permutation(n)
    n_val = int(math.ceil(frac * n)) if n else 0
    return np.sort(perm[n_val:]), np.sort(perm[:n_val])


def val_loss(model, x, y):
    if x.shape[0] == 0:
        return float("nan")
    model.eval()
    with torch.no_grad():
        g, _ = model(x)
        return F.cross_entropy(g, y).item()


def epoch_batches(n_a, n_b, bs, gen):
    pa, pb = torch.randperm(n_a, generator=gen), torch.randperm(n_b, generator=gen)
    for k in range(min(n_a // bs, n_b // bs)):
        yield pa[k * bs:(k + 1) * bs], pb[k * bs:(k + 1) * bs]


def make_opt(model, arch):
    opt = torch.optim.Adam(model.parameters(), lr=LR[arch], betas=(0.5, 0.999), eps=1e-8)
    sched = torch.optim.lr_scheduler.ReduceLROnPlateau(opt, mode="min", factor=0.2, patience=5)
    return opt, sched


def dann_iteration(model, opt, xs, ys, xt, zeros, ones):
    opt.zero_grad()
    model.train()
    g, d = model(xs)
    (0.5 * F.cross_entropy(g, ys) + 0.1 * F.cross_entropy(d, zeros)).backward()
    opt.step()
    _, d = model(xt)
    (0.025 * F.cross_entropy(d, ones)).backward()
    opt.step()


def step3_iteration(model, opt, xs, ys, xt, yt, zeros, ones):
    opt.zero_grad()
    model.train()
    g, d = model(xs)
    (0.5 * F.cross_entropy(g, ys) + 0.1 * F.cross_entropy(d, zeros)).backward()
    opt.step()
    g, d = model(xt)
    (0.5 * F.cross_entropy(g, yt) + 0.05 * F.cross_entropy(d, ones)).backward()
    opt.step()


def run_session(args, init_state, data, threads, setters, blas, blas_libs):
    xs_tr, ys_tr, xs_val, ys_val, xt = data
    blas_threads = set_threads(threads, setters)
    model = build(args.arch, args.n_inputs, args.classes)
    model.load_state_dict(init_state)

    # untimed warm-up on a throw-away copy (allocator, oneDNN primitive caches, thread pools)
    warm = build(args.arch, args.n_inputs, args.classes)
    warm.load_state_dict(init_state)
    wopt, _ = make_opt(warm, args.arch)
    b = min(args.batch_dann, xs_tr.shape[0], xt.shape[0])
    if b >= 2:
        z, o = torch.zeros(b, dtype=torch.long), torch.ones(b, dtype=torch.long)
        dann_iteration(warm, wopt, xs_tr[:b], ys_tr[:b], xt[:b], z, o)
    del warm, wopt

    # S. supervised training of a fresh model from the same initial weights (timed on its own)
    torch.manual_seed(args.seed)
    gen = torch.Generator().manual_seed(args.seed)
    t_sup0 = time.perf_counter()
    iters_sup = 0
    if args.epochs_supervised > 0:
        sup = build(args.arch, args.n_inputs, args.classes)
        sup.load_state_dict(init_state)
        sopt, ssched = make_opt(sup, args.arch)
        bs = args.batch_dann
        n = xs_tr.shape[0]
        for _ in range(args.epochs_supervised):
            perm = torch.randperm(n, generator=gen)
            for k in range(n // bs):
                idx = perm[k * bs:(k + 1) * bs]
                sopt.zero_grad()
                sup.train()
                g, _ = sup(xs_tr.index_select(0, idx))
                F.cross_entropy(g, ys_tr.index_select(0, idx)).backward()
                sopt.step()
                iters_sup += 1
            vl_sup = val_loss(sup, xs_val, ys_val)
            if not math.isnan(vl_sup):
                ssched.step(vl_sup)
        del sup, sopt
    supervised_s = time.perf_counter() - t_sup0

    torch.manual_seed(args.seed)
    gen = torch.Generator().manual_seed(args.seed)
    rng = np.random.RandomState(args.seed + 1)

    # 1. DANN
    t0 = time.perf_counter()
    opt, sched = make_opt(model, args.arch)
    bs = args.batch_dann
    zeros, ones = torch.zeros(bs, dtype=torch.long), torch.ones(bs, dtype=torch.long)
    iters_dann, vl_dann = 0, float("nan")
    for _ in range(args.epochs_dann):
        for ia, ib in epoch_batches(xs_tr.shape[0], xt.shape[0], bs, gen):
            dann_iteration(model, opt, xs_tr.index_select(0, ia), ys_tr.index_select(0, ia),
                           xt.index_select(0, ib), zeros, ones)
            iters_dann += 1
        vl_dann = val_loss(model, xs_val, ys_val)
        if not math.isnan(vl_dann):
            sched.step(vl_dann)
    t1 = time.perf_counter()

    # 2. relabel
    model.eval()
    with torch.no_grad():
        probs = torch.cat([torch.softmax(model(xt[k:k + INFER_BATCH])[0], dim=1)
                           for k in range(0, xt.shape[0], INFER_BATCH)])
    t1b = time.perf_counter()
    labels = scadann_heuristic(probs.numpy(), theta=0.65, W=30, L_same=40, L_trans=40, L_back=10, jump=0.25,
                               look_back=True)
    t2 = time.perf_counter()

    # 3. step 3
    keep = np.nonzero(labels >= 0)[0]
    p_tr, p_val = split(len(keep), 0.2, rng)
    keep_t = torch.from_numpy(keep)
    xp, yp = xt.index_select(0, keep_t), torch.from_numpy(labels[keep])
    xp_tr, yp_tr = xp[torch.from_numpy(p_tr)], yp[torch.from_numpy(p_tr)]
    xp_val, yp_val = xp[torch.from_numpy(p_val)], yp[torch.from_numpy(p_val)]
    opt, sched = make_opt(model, args.arch)
    bs = args.batch_step3
    zeros, ones = torch.zeros(bs, dtype=torch.long), torch.ones(bs, dtype=torch.long)
    iters_s3, vl = 0, float("nan")
    for _ in range(args.epochs_step3):
        for ia, ib in epoch_batches(xs_tr.shape[0], xp_tr.shape[0], bs, gen):
            step3_iteration(model, opt, xs_tr.index_select(0, ia), ys_tr.index_select(0, ia),
                            xp_tr.index_select(0, ib), yp_tr.index_select(0, ib), zeros, ones)
            iters_s3 += 1
        vl = val_loss(model, xp_val, yp_val)
        if not math.isnan(vl):
            sched.step(vl)
    t3 = time.perf_counter()
    if iters_s3 == 0 and args.epochs_step3 > 0:
        print(f"warning: step 3 ran no iteration ({len(p_tr)} pseudo-labelled training windows < batch {bs})",
              file=sys.stderr)

    def num(v):
        return None if math.isnan(v) else v

    return {"impl": "pytorch", "torch": torch.__version__, "blas": blas, "arch": args.arch, "threads": threads,
            "n_source": int(xs_tr.shape[0] + xs_val.shape[0]), "n_target": int(xt.shape[0]),
            "kept": int(len(keep)), "epochs_dann": args.epochs_dann, "epochs_step3": args.epochs_step3,
            "dann_s": t1 - t0, "relabel_s": t2 - t1, "step3_s": t3 - t2, "total_s": t3 - t0,
            "final_val_loss": num(vl),
            "relabel_infer_s": t1b - t1, "relabel_heuristic_s": t2 - t1b,
            "n_val_source": int(xs_val.shape[0]), "n_pseudo_train": int(len(p_tr)), "n_pseudo_val": int(len(p_val)),
            "iters_dann": iters_dann, "iters_step3": iters_s3, "final_val_loss_dann": num(vl_dann),
            "supervised_s": supervised_s, "epochs_supervised": args.epochs_supervised, "iters_supervised": iters_sup,
            "blas_libs": blas_libs, "blas_threads": blas_threads,
            "mkldnn": bool(torch.backends.mkldnn.is_available() and torch.backends.mkldnn.enabled),
            "build_blas": build_config("BLAS_INFO"), "build_onednn": build_config("oneDNN"),
            "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY")}


def build_config(key):
    """What torch.__config__.show() says about `key`: BLAS_INFO=<value>, or the line naming
    oneDNN (MKL-DNN) and its version; "?" if it says nothing."""
    text = torch.__config__.show()
    if key == "oneDNN":
        m = re.search(r"^.*(oneDNN|MKL-DNN|mkldnn).*$", text, re.MULTILINE | re.IGNORECASE)
        return m.group(0).strip(" -") if m else "?"
    m = re.search(key + r"=([^,\s]+)", text)
    return m.group(1) if m else "?"


def synthetic(args, n_s, n_t):
    """Seeded random data of the right shapes: Gaussian classes, noise sd 2, class means about 10 (tsd-dnn) or
    40 (convnet) apart, so that after 2 epochs a model is right most of the time but not always. The target is
    in time order, runs of 60..139 windows of one class (like recordings), with a fixed domain shift.
    Returns (xs, ys, xt, yt); yt is never used by the protocol."""
    rng = np.random.RandomState(args.seed)
    shape = (4, 10, 24) if args.arch == "convnet" else (args.n_inputs,)
    scale = (40.0 if args.arch == "convnet" else 10.0) / math.sqrt(2.0 * int(np.prod(shape)))
    mu = (scale * rng.normal(0.0, 1.0, (args.classes,) + shape)).astype(np.float32)
    shift = rng.normal(0.0, 0.3, shape).astype(np.float32)
    ys = rng.randint(args.classes, size=n_s).astype(np.int64)
    xs = mu[ys] + rng.normal(0.0, 2.0, (n_s,) + shape).astype(np.float32)
    yt = np.empty(n_t, dtype=np.int64)
    k = 0
    while k < n_t:
        run = int(rng.randint(60, 140))
        yt[k:k + run] = rng.randint(args.classes)
        k += run
    xt = mu[yt] + shift + rng.normal(0.0, 2.0, (n_t,) + shape).astype(np.float32)
    return xs.astype(np.float32), ys, xt.astype(np.float32), yt


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--self-test", action="store_true")
    ap.add_argument("--source-x")
    ap.add_argument("--source-y")
    ap.add_argument("--target-x")
    ap.add_argument("--synthetic", nargs=2, type=int, metavar=("N_S", "N_T"))
    ap.add_argument("--n-inputs", type=int, default=385, help="TSD inputs for --synthetic (385 for 10 ch, 252 for 8)")
    ap.add_argument("--arch", choices=("tsd-dnn", "convnet"))
    ap.add_argument("--classes", type=int, default=11)
    ap.add_argument("--epochs-dann", type=int, default=20)
    ap.add_argument("--epochs-step3", type=int, default=20)
    ap.add_argument("--epochs-supervised", type=int, default=20)
    ap.add_argument("--batch-dann", type=int, default=128)
    ap.add_argument("--batch-step3", type=int, default=64)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--init")
    ap.add_argument("--save-synthetic", metavar="DIR",
                    help="with --synthetic: also write DIR/source_x.npy, source_y.npy, target_x.npy (and target_y.npy, "
                         "never read) so the C++ side can run on the very same data")
    args = ap.parse_args()
    if args.self_test:
        return self_test()
    if not args.arch:
        ap.error("--arch is required")
    if args.synthetic:
        xs, ys, xt, yt = synthetic(args, *args.synthetic)
        if args.save_synthetic:
            os.makedirs(args.save_synthetic, exist_ok=True)
            for name, arr in (("source_x", xs), ("source_y", ys), ("target_x", xt), ("target_y", yt)):
                np.save(os.path.join(args.save_synthetic, name + ".npy"), arr)
    else:
        if not (args.source_x and args.source_y and args.target_x):
            ap.error("give --source-x, --source-y and --target-x, or --synthetic N_S N_T")
        xs = np.ascontiguousarray(np.load(args.source_x), dtype=np.float32)
        ys = np.load(args.source_y)
        xt = np.ascontiguousarray(np.load(args.target_x), dtype=np.float32)
        if ys.dtype not in (np.int32, np.int64) or ys.shape != (xs.shape[0],):
            ap.error(f"--source-y must be int32/int64 of shape ({xs.shape[0]},), got {ys.dtype} {ys.shape}")
        ys = ys.astype(np.int64)
    want = (4, 10, 24) if args.arch == "convnet" else None
    if args.arch == "tsd-dnn":
        if xs.ndim != 2:
            ap.error(f"tsd-dnn wants (N, n_inputs) inputs, got {xs.shape}")
        args.n_inputs = xs.shape[1]
        want = (args.n_inputs,)
    if xs.shape[1:] != want or xt.shape[1:] != want:
        ap.error(f"inputs must be (N, {want}); source {xs.shape}, target {xt.shape}")
    if ys.min() < 0 or ys.max() >= args.classes:
        ap.error(f"source labels outside 0..{args.classes - 1}")
    threads = [int(t) for t in args.threads.split(",") if t.strip()]

    torch.manual_seed(args.seed)
    model = build(args.arch, args.n_inputs, args.classes)
    if args.init:
        load_init(model, args.init)
    init_state = copy.deepcopy(model.state_dict())
    del model

    tr, va = split(xs.shape[0], 0.1, np.random.RandomState(args.seed))
    xs_t, ys_t = torch.from_numpy(xs), torch.from_numpy(ys)
    data = (xs_t[torch.from_numpy(tr)].contiguous(), ys_t[torch.from_numpy(tr)].contiguous(),
            xs_t[torch.from_numpy(va)].contiguous(), ys_t[torch.from_numpy(va)].contiguous(),
            torch.from_numpy(xt))
    blas, blas_libs, setters = blas_info()
    for t in threads:
        print(json.dumps(run_session(args, init_state, data, t, setters, blas, blas_libs)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
