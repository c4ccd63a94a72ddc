#!/usr/bin/env python3
"""Writes the seed corpus of every fuzz target into tests/fuzz/corpus/<target>/ from real snippets
of tests/data (and, for the binary formats, small files built here to the formats' documents:
bundle.hpp, store.hpp). Run from anywhere: python3 tests/fuzz/make_corpus.py [model.myom ...]
(the model files to seed model_file with, e.g. small LDA files from `myoflow model fit-lda`).
corpus/record/ comes from `build-fuzz/fuzz/fuzz-make-record-seed <dir>` (the record writer).
Each seed is at most a few KB; the option byte some targets read first is set per seed."""
import os, struct, sys, zlib, glob, shutil

here = os.path.dirname(os.path.abspath(__file__))
repo = os.path.dirname(os.path.dirname(here))
data = os.path.join(repo, "tests", "data")
out = os.path.join(here, "corpus")
LIMIT = 4096


def put(target, name, content):
    d = os.path.join(out, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(content)


def head_lines(path, n):
    with open(path, "rb") as f:
        lines = f.read().split(b"\n")
    text = b"\n".join(lines[:n])
    return text[:LIMIT]


def main():
    # corpus/record/ is written by the record writer itself (build-fuzz/fuzz/fuzz-make-record-seed)
    # and corpus/model_file/ only when model files are given: both are left alone otherwise.
    for t in ["csv", "dataset_3dc", "kanoga", "npy", "bundle", "session_store", "uri", "graph"] + (["model_file"] if sys.argv[1:] else []):
        shutil.rmtree(os.path.join(out, t), ignore_errors=True)
    # csv: option byte 0 (comma, no header, no label column), then the file.
    for p in sorted(glob.glob(os.path.join(data, "ingest", "csv", "*")) + glob.glob(os.path.join(data, "ingest", "bad", "csv", "*"))):
        name = os.path.basename(p)
        opt = {"tab_header.tsv": 0x02 | 0x04, "three_channels_labelled.csv": 0x08}.get(name, 0)
        put("csv", name, bytes([opt]) + head_lines(p, 40))
    # 3dc and kanoga: the first lines of real files, and the bad ones.
    for p in sorted(glob.glob(os.path.join(data, "3dc", "Participant1", "*", "EMG", "*.txt"))[:3]):
        put("dataset_3dc", os.path.basename(os.path.dirname(os.path.dirname(p))) + "_" + os.path.basename(p), head_lines(p, 30))
    for p in sorted(glob.glob(os.path.join(data, "ingest", "bad", "3dc", "**", "*.txt"), recursive=True)):
        put("dataset_3dc", "bad_" + os.path.basename(p), head_lines(p, 30))
    for p in sorted(glob.glob(os.path.join(data, "kanoga", "**", "*.csv"), recursive=True))[:3]:
        put("kanoga", os.path.basename(p), head_lines(p, 30))
    # npy: option byte 0, then the array.
    for p in sorted(glob.glob(os.path.join(data, "ingest", "npy", "*.npy")) + glob.glob(os.path.join(data, "ingest", "bad", "npy", "*.npy"))):
        with open(p, "rb") as f:
            b = f.read()[:LIMIT]
        opt = 1 if "channel_major" in p else 0
        put("npy", os.path.basename(p), bytes([opt]) + b)
    # bundle: two tiny recordings to bundle.hpp's format (integer and float encoding).
    put("bundle", "two_recordings.myob", bytes([1]) + bundle([
        ("P1/train/EMG/3dc_EMG_gesture_0_0.txt", 0, 0, 2, 1000.0, [[1, -2], [3, 4], [5, 6]], [0, 0, 1], 1),
        ("float", 1, 1001, 1, 2000.0, [[0.5], [-1.25]], [-1, -1], 2)]))
    # session store: header and one record of each type adapt writes.
    put("session_store", "records.log", store([(5, struct.pack("<I", 1)),
                                              (1, struct.pack("<QIiI", 0, 1, 2, 3) + struct.pack("<3f", 0.5, 1.5, -2)),
                                              (2, struct.pack("<QQiI", 0, 1, 3, 2) + struct.pack("<2f", 0.25, 0.75)),
                                              (3, struct.pack("<QQiIQ", 0, 4, 1, 0, 1)),
                                              (4, struct.pack("<QQ", 5, 2))]))
    put("session_store", "torn_tail.log", store([(5, struct.pack("<I", 7))])[:-2])
    put("session_store", "empty.log", b"")
    # uri: the forms docs/ingest.md shows.
    for i, u in enumerate(["3dc:../shared/data/3dc-dataset?participant=1&split=train&cycles=0-3&gestures=0,2,4",
                           "kanoga:/data/kanoga?subject=1&day=2&trials=1-4&motions=1-8&order=shuffled&seed=3",
                           "longterm3dc:/data/lt?participant=0&session=evaluation2",
                           "csv:rec%20one.csv?rate_hz=1000&delimiter=tab&skip_rows=1&label_column=last",
                           "npy:emg.npy?rate_hz=2000&layout=channel-major&labels=l.npy",
                           "bundled:?split=test&cycles=0&gestures=3-1",
                           "synthetic:?channels=4&rate_hz=1000&gestures=3&gesture_s=0.1&duration_s=1"]):
        put("uri", f"uri{i}.txt", u.encode())
    # graph: every shipped graph and every bad one the unit tests use.
    for p in sorted(glob.glob(os.path.join(repo, "pipeline", "graphs", "*.yaml")) + glob.glob(os.path.join(data, "graphs", "*.yaml"))):
        with open(p, "rb") as f:
            put("graph", os.path.basename(p), f.read()[:LIMIT])
    # model_file: the files given (option byte 1: also parse with the CRC made right).
    for p in sys.argv[1:]:
        with open(p, "rb") as f:
            put("model_file", os.path.basename(p), bytes([1]) + f.read())


def bundle(recs):
    b = b"MYOFLOWB" + struct.pack("<II", 1, len(recs))
    for origin, sid, rid, ch, rate, samples, labels, enc in recs:
        n = len(samples)
        runs = []
        for l in labels:
            if runs and runs[-1][0] == l:
                runs[-1][1] += 1
            else:
                runs.append([l, 1])
        fl = b"".join(struct.pack("<f", v) for row in samples for v in row)
        text_crc = zlib.crc32("\n".join(",".join(str(int(v)) for v in row) for row in samples).encode()) if enc == 1 else 0
        h = struct.pack("<I", len(origin)) + origin.encode() + struct.pack("<IIIdQII", sid, rid, ch, rate, n, enc, len(runs))
        h += b"".join(struct.pack("<iI", l, c) for l, c in runs) + struct.pack("<II", text_crc, zlib.crc32(fl))
        h += struct.pack("<I", zlib.crc32(h))
        res = []
        for c in range(ch):
            prev = 0
            for s in range(n):
                if enc == 1:
                    x = int(samples[s][c]); d = x - prev; prev = x
                    res.append(((d << 1) ^ (d >> 31)) & 0xffffffff)
                else:
                    x = struct.unpack("<I", struct.pack("<f", samples[s][c]))[0]
                    res.append(x ^ prev); prev = x
        planes = bytes((r >> (8 * k)) & 0xff for k in range(4) for r in res)
        z = zlib.compress(planes, 9)
        b += h + struct.pack("<Q", len(z)) + z
    return b


def store(records):
    b = b"MYOFLOW-STORE\0" + struct.pack("<H", 1)
    for t, payload in records:
        crc = zlib.crc32(payload, zlib.crc32(bytes([t])))
        b += struct.pack("<IIIB3x", 0x5253464D, len(payload), crc, t) + payload
    return b


if __name__ == "__main__":
    main()
