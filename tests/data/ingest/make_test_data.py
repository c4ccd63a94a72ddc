#!/usr/bin/env python3
"""Writes the small test data of tests/unit/ingest (standard library only; run from anywhere).

  tests/data/3dc/          mini 3DC tree cut from the real Participant1 (needs ../shared/data)
  tests/data/kanoga/       mini Kanoga tree cut from the real sub1 (needs ../shared/data)
  tests/data/longterm3dc/  synthetic tree in the Long-term 3DC layout (the dataset is not available here)
  tests/data/ingest/       CSV and NPY recordings, and bad/ with one file per bad-input case

The files are committed; this script documents how they were made and remakes them.
"""
import math
import os
import struct
from datetime import datetime, timedelta

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.dirname(HERE)                      # tests/data
REPO = os.path.dirname(os.path.dirname(DATA))     # the repository
SHARED = os.path.join(os.path.dirname(REPO), "shared", "data")


def write(path, text, mode="w"):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, mode, newline="") as f:
        f.write(text)


def npy(path, dtype, shape, values):
    """A .npy file, format 1.0, C order. dtype '<f4', '<f8' or '<i4'."""
    fmt = {"<f4": "f", "<f8": "d", "<i4": "i"}[dtype]
    dims = ", ".join(str(d) for d in shape) + ("," if len(shape) == 1 else "")
    header = "{'descr': '%s', 'fortran_order': False, 'shape': (%s), }" % (dtype, dims)
    pad = 64 - (10 + len(header) + 1) % 64
    header = header + " " * (pad % 64) + "\n"
    body = struct.pack("<%d%s" % (len(values), fmt), *values)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header.encode() + body)


def cut_real_data():
    src3 = os.path.join(SHARED, "3dc-dataset", "Participant1")
    if not os.path.isdir(src3):
        print("no ../shared/data: keeping the committed cuts of real data")
        return
    # 3DC: 2 splits x 2 cycles x 2 gestures, the first 20 + 5 * (2 * cycle + gesture) lines of each.
    for split in ("train", "test"):
        for c in (0, 1):
            for g in (0, 1):
                name = "3dc_EMG_gesture_%d_%d.txt" % (c, g)
                lines = open(os.path.join(src3, split, "EMG", name)).read().split("\n")
                n = 20 + 5 * (2 * c + g)
                text = "\n".join(lines[:n])
                # As in the dataset no newline after the last line, except one file that has it.
                if split == "train" and c == 1 and g == 1:
                    text += "\n"
                write(os.path.join(DATA, "3dc", "Participant1", split, "EMG", name), text)
    # Kanoga: sub1, days 1 and 2, motions 1-2, trials 1-2, first 6 rows (with the final newline, as upstream).
    srck = os.path.join(SHARED, "longterm-myo-kanoga2020", "sub1")
    for d in (1, 2):
        for m in (1, 2):
            for t in (1, 2):
                name = "D%dM%dT%d.csv" % (d, m, t)
                lines = open(os.path.join(srck, "day%d" % d, name)).read().split("\n")
                write(os.path.join(DATA, "kanoga", "sub1", "day%d" % d, name), "\n".join(lines[:6]) + "\n")


def emg_rows(n, offset):
    return ["%s" % ",".join(str((i * 7 + c * 13 + offset) % 201 - 100) for c in range(10)) for i in range(n)]


def iso(t, sep=" "):
    return t.isoformat(sep=sep, timespec="microseconds")


T0 = datetime(2019, 5, 1, 10, 0, 0)


def ms(x):
    return timedelta(microseconds=round(x * 1000))


def evaluation(folder, n, prompts, extra_leading=0, emg_ts_sep=" ", prompt_sep="T"):
    """An evaluation session: n samples 1 ms apart from T0; prompts = [(ms after T0, gesture)]."""
    write(os.path.join(folder, "3dc_EMG_gesture.txt"), "\n".join(emg_rows(n, len(prompts))))
    ts = [iso(T0 + ms(i - extra_leading), emg_ts_sep) for i in range(n + extra_leading)]
    write(os.path.join(folder, "3dc_EMG_Timestamp_gesture.txt"), "\n".join(ts) + "\n")
    write(os.path.join(folder, "timestamps.txt"), "".join(iso(T0 + ms(t), prompt_sep) + "\n" for t, _ in prompts))
    write(os.path.join(folder, "gesture_asked.txt"), "".join("%.1f\n" % g for _, g in prompts))


def training(folder, day):
    for c in (0, 1):
        for g in (0, 1):
            rows = emg_rows(10 + c * 2 + g, 100 * day + 10 * c + g)
            write(os.path.join(folder, "EMG", "3dc_EMG_gesture_%d_%d.txt" % (c, g)), "\n".join(rows))
            write(os.path.join(folder, "EMG", "3dc_EMG_Timestamp_gesture_%d_%d.txt" % (c, g)),
                  "\n".join(iso(T0 + timedelta(days=day) + ms(i)) for i in range(len(rows))))


def longterm_tree():
    p = os.path.join(DATA, "longterm3dc", "Participant0")
    training(os.path.join(p, "Training0"), 0)
    training(os.path.join(p, "Training1"), 1)
    # Evaluation0: 1000 samples, 3 extra leading timestamp lines; the prompts exercise every part of the rule
    # (see tests/data/longterm3dc/README.md for the expected labels).
    evaluation(os.path.join(p, "Evaluation0"), 1000,
               [(130.5, 3), (323.5, 0), (500.2, 7), (510.0, 10), (875.0, 5)], extra_leading=3)
    # Evaluation1: a prompt before the first sample, one mid-way, one after the end.
    evaluation(os.path.join(p, "Evaluation1"), 300, [(-1000.0, 1), (100.0, 2), (10000.0, 4)],
               emg_ts_sep="T", prompt_sep=" ")
    # Evaluation2 (day 1): one prompt at the start.
    evaluation(os.path.join(p, "Evaluation2"), 200, [(0.0, 6)])


def generic():
    g = os.path.join(HERE)
    # 3 channels and a label column last; CRLF line ends; a trailing blank line.
    rows = ["%g,%g,%g,%d" % (0.5 * i, -0.25 * i, 1e-3 * i * i, i // 4) for i in range(8)]
    write(os.path.join(g, "csv", "three_channels_labelled.csv"), "\r\n".join(rows) + "\r\n\r\n")
    # Tab-separated with a header line, label in column 0.
    write(os.path.join(g, "csv", "tab_header.tsv"),
          "label\tch0\tch1\n" + "".join("%d\t%d\t%.3f\n" % (i % 2, i, i / 8) for i in range(5)))
    # NPY: [sample][channel] float32 5x3, channel-major float64 3x5, 1-D int16-free int32 labels.
    vals = [float(s * 10 + c) + 0.5 for s in range(5) for c in range(3)]
    npy(os.path.join(g, "npy", "emg_5x3_f4.npy"), "<f4", (5, 3), vals)
    npy(os.path.join(g, "npy", "emg_3x5_channel_major_f8.npy"), "<f8", (3, 5),
        [vals[s * 3 + c] for c in range(3) for s in range(5)])
    npy(os.path.join(g, "npy", "labels_5_i4.npy"), "<i4", (5,), [-1, 0, 0, 2, 2])
    npy(os.path.join(g, "npy", "one_channel_f4.npy"), "<f4", (4,), [1.0, 2.0, 3.0, 4.0])


def bad():
    b = os.path.join(HERE, "bad")
    # 3DC format defects, one per gesture file of cycle 0 (cycle 1 is absent: a missing file).
    e = os.path.join(b, "3dc", "Participant1", "train", "EMG")
    good = ["77,-878,62,-17,-11,-21,38,66,182,15", "85,-1207,61,-17,-5,-22,30,68,170,30",
            "78,-1220,51,-13,2,-22,6,56,129,20"]
    cases = {
        0: "\n".join(good),                                                     # fine
        1: "\n".join([good[0], good[1], "78,-1220,51,-13,2,-22,6,56,129"]),     # line 3: 9 values
        2: "\n".join([good[0], "85,-1207,12a,-17,-5,-22,30,68,170,30", good[2]]),  # line 2: not a number
        3: "\n".join([good[0], "85,-1207,61,-17,1.5,-22,30,68,170,30", good[2]]),  # line 2: not an integer
        4: "",                                                                    # empty file
        5: "\n".join([good[0], good[1], "78,-1220,51,-1"]),                     # truncated last line
        6: "\n".join([good[0], "", good[2]]),                                   # blank line inside
        7: "\n".join(["77,-878,62,nan,-11,-21,38,66,182,15", good[1]]),         # NaN
        8: "\n".join([good[0], "85,-1207,61,-17,-5,-22,30,99999999,170,30"]),   # beyond 2^24
        9: "\r\n".join(good) + "\r\n",                                          # CRLF: fine
        10: "\n".join([good[0], good[1] + ","]),                                # trailing comma: empty value
    }
    for g, text in cases.items():
        write(os.path.join(e, "3dc_EMG_gesture_0_%d.txt" % g), text)

    c = os.path.join(b, "csv")
    write(os.path.join(c, "nan.csv"), "1,2,3\n4,NaN,6\n")
    write(os.path.join(c, "inf.csv"), "1,2,3\n4,5,-inf\n")
    write(os.path.join(c, "columns.csv"), "1,2,3\n4,5,6\n7,8\n9,10,11\n")
    write(os.path.join(c, "text.csv"), "1,2,3\n4,abc,6\n")
    write(os.path.join(c, "empty.csv"), "")
    write(os.path.join(c, "header.csv"), "a,b,c\n1,2,3\n")
    write(os.path.join(c, "huge.csv"), "1,2,3\n4,1e39,6\n")
    write(os.path.join(c, "label_fraction.csv"), "1,2,0\n4,5,2.5\n")
    write(os.path.join(c, "label_below.csv"), "1,2,0\n4,5,-2\n")
    write(os.path.join(c, "blank_inside.csv"), "1,2,3\n\n4,5,6\n")

    n = os.path.join(b, "npy")
    npy(os.path.join(n, "nan_5x3_f4.npy"), "<f4", (5, 3), [0.0] * 7 + [float("nan")] + [0.0] * 7)
    npy(os.path.join(n, "inf_5x3_f8.npy"), "<f8", (5, 3), [0.0] * 14 + [float("inf")])
    npy(os.path.join(n, "labels_4_i4.npy"), "<i4", (4,), [0, 0, 1, 1])
    npy(os.path.join(n, "labels_fraction_5_f4.npy"), "<f4", (5,), [0.0, 0.0, 1.5, 1.0, 1.0])
    npy(os.path.join(n, "three_d_2x2x2_f4.npy"), "<f4", (2, 2, 2), [0.0] * 8)
    npy(os.path.join(n, "empty_0x3_f4.npy"), "<f4", (0, 3), [])
    npy(os.path.join(n, "truncated_5x3_f4.npy"), "<f4", (5, 3), [1.0] * 15)
    with open(os.path.join(n, "truncated_5x3_f4.npy"), "r+b") as f:
        f.truncate(os.path.getsize(os.path.join(n, "truncated_5x3_f4.npy")) - 10)

    # Long-term evaluation defects.
    lt = os.path.join(b, "longterm3dc", "Participant0")
    evaluation(os.path.join(lt, "Evaluation0"), 200, [(0.0, 1), (50.0, 2)])
    write(os.path.join(lt, "Evaluation0", "gesture_asked.txt"), "1.0\n")          # 2 prompts, 1 gesture
    evaluation(os.path.join(lt, "Evaluation1"), 200, [(0.0, 1)])
    ts = open(os.path.join(lt, "Evaluation1", "3dc_EMG_Timestamp_gesture.txt")).read().split("\n")
    write(os.path.join(lt, "Evaluation1", "3dc_EMG_Timestamp_gesture.txt"), "\n".join(ts[:150]) + "\n")  # too few
    evaluation(os.path.join(lt, "Evaluation2"), 200, [(0.0, 1)], extra_leading=2)
    ts = open(os.path.join(lt, "Evaluation2", "3dc_EMG_Timestamp_gesture.txt")).read().split("\n")
    ts[5] = "2019-05-01 10:00:00,003xyz"                                             # line 6: not a time
    write(os.path.join(lt, "Evaluation2", "3dc_EMG_Timestamp_gesture.txt"), "\n".join(ts))
    evaluation(os.path.join(lt, "Evaluation3"), 200, [(0.0, 1), (50.0, 2)])
    write(os.path.join(lt, "Evaluation3", "gesture_asked.txt"), "1.0\n3.5\n")     # line 2: not a gesture
    evaluation(os.path.join(lt, "Evaluation4"), 200, [(0.0, 1)])
    os.remove(os.path.join(lt, "Evaluation4", "gesture_asked.txt"))                # missing file


if __name__ == "__main__":
    cut_real_data()
    longterm_tree()
    generic()
    bad()
    print("test data written under", DATA)
