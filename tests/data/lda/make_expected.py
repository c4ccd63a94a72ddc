#!/usr/bin/python3
"""Writes the scikit-learn reference values the LDA unit test (tests/unit/model/lda_test.cpp) checks against.

Run from anywhere, with Debian's python3-sklearn (use /usr/bin/python3, not a pyenv shim):

    /usr/bin/python3 tests/data/lda/make_expected.py [--myoflow build/bin/myoflow] [--src DIR]

It extracts HTD features (10 channels x 4 = 40 per window) from cycles 0 and 1 of the bundled
3DC participant with `myoflow extract` (or takes an existing extract folder with --src), trains
sklearn's LinearDiscriminantAnalysis (defaults: solver 'svd', no shrinkage, priors from the class
frequencies, tol 1e-4) on the session 0 (train split) windows and predicts the session 1 (test
split) windows. The features are stored as the float32 values `myoflow extract` wrote and fitted
as float64 (the exact widening the C++ side does too): sklearn would otherwise fit in float32.
A second, two-class fit (labels 0 and 1 only) covers sklearn's binary special case.
"""

import argparse
import os
import platform
import subprocess
import sys
import tempfile

import numpy as np
import scipy
import sklearn
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
SOURCE = "bundled:?cycles=0,1"


def margin(decision):
    """Smallest gap between the best and second-best decision value (binary: |score|)."""
    if decision.ndim == 1:
        return float(np.min(np.abs(decision)))
    top = np.sort(decision, axis=1)
    return float(np.min(top[:, -1] - top[:, -2]))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--myoflow", default=os.path.join(ROOT, "build", "bin", "myoflow"))
    ap.add_argument("--src", help="an existing `myoflow extract --features htd` folder")
    ap.add_argument("--out", default=HERE)
    a = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        src = a.src
        if src is None:
            src = tmp
            subprocess.run([a.myoflow, "extract", "--source", SOURCE, "--features", "htd", "--out", src], check=True)
        feats = np.load(os.path.join(src, "htd.npy"))      # (windows, 10, 4) float32
        labels = np.load(os.path.join(src, "labels.npy"))  # (windows,) int32
        windows = np.load(os.path.join(src, "windows.npy"))  # (windows, 4): session, recording, k, first
    X = feats.reshape(feats.shape[0], -1)  # (windows, 40), [channel][feature] flattened in C order
    assert X.dtype == np.float32 and X.shape[1] == 40, (X.dtype, X.shape)
    train, test = windows[:, 0] == 0, windows[:, 0] == 1
    train_X, train_y = X[train], labels[train].astype(np.int32)
    test_X, test_y = X[test], labels[test].astype(np.int32)

    lda = LinearDiscriminantAnalysis().fit(train_X.astype(np.float64), train_y)
    assert list(lda.classes_) == list(range(len(lda.classes_)))
    pred = lda.predict(test_X.astype(np.float64)).astype(np.int32)
    proba = lda.predict_proba(test_X.astype(np.float64))
    dec = lda.decision_function(test_X.astype(np.float64))

    # Binary case: classes 0 and 1 only, rows in the same order.
    btr, bte = train_y <= 1, test_y <= 1
    blda = LinearDiscriminantAnalysis().fit(train_X[btr].astype(np.float64), train_y[btr])
    bpred = blda.predict(test_X[bte].astype(np.float64)).astype(np.int32)
    bproba = blda.predict_proba(test_X[bte].astype(np.float64))
    bdec = blda.decision_function(test_X[bte].astype(np.float64))

    out = a.out
    save = lambda name, arr: np.save(os.path.join(out, name), arr)
    save("train_X.npy", train_X)                       # (2144, 40) float32
    save("train_y.npy", train_y)                       # (2144,) int32
    save("test_X.npy", test_X)                         # (1979, 40) float32
    save("test_y.npy", test_y)                         # (1979,) int32, ground truth (for the accuracy)
    save("expected_predictions.npy", pred)             # (1979,) int32
    save("expected_proba.npy", proba)                  # (1979, 11) float64
    save("expected_coef.npy", lda.coef_)               # (11, 40) float64
    save("expected_intercept.npy", lda.intercept_)     # (11,) float64
    save("expected_binary_predictions.npy", bpred)     # (test windows of labels 0 and 1,) int32
    save("expected_binary_proba.npy", bproba)          # (..., 2) float64
    save("expected_binary_coef.npy", blda.coef_)       # (1, 40) float64
    save("expected_binary_intercept.npy", blda.intercept_)  # (1,) float64

    print(f"python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
          f"scikit-learn {sklearn.__version__}")
    print(f"train {train_X.shape}, test {test_X.shape}, classes {len(lda.classes_)}, "
          f"test accuracy {np.mean(pred == test_y):.4f}, smallest decision margin {margin(dec):.3g}")
    print(f"binary: train {int(btr.sum())}, test {int(bte.sum())}, test accuracy {np.mean(bpred == test_y[bte]):.4f}, "
          f"smallest |decision| {margin(bdec):.3g}")
    print(f"explained variance ratio (first 3): {lda.explained_variance_ratio_[:3]}")


if __name__ == "__main__":
    sys.exit(main())
