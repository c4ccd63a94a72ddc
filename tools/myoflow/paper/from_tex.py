#!/usr/bin/env python3
"""Writes longterm3dc-offline.csv and longterm3dc-dynamic.csv from the paper's LaTeX tables.

usage: from_tex.py <scadann-paper.tex>   (in this folder; 3dc-within.csv was typed by hand)

Each cell of those tables is a column of values (mean, STD[, Friedman rank], H0, Cohen's Dz) as
the row header lists them; they are copied as printed ("N\\A" becomes N/A).
"""
import re
import sys

METHODS = ["none", "dann", "vada", "dirt-t", "adabn", "mv", "scadann"]
NETS = {"Spectrogram ConvNet": "convnet", "TSD DNN": "tsd-dnn"}
FIELDS = {"STD": "std", "Friedman Rank": "rank", "H0": "h0", "Cohen's Dz": "dz"}


def table(tex, label):
    start = tex.index("\\label{%s}" % label)
    return tex[start:tex.index("\\end{table}", start)]


def clean(v):
    v = v.strip().replace("\\%", "").replace("N\\textbackslash{}A", "N/A").replace("\\textless{}", "<")
    return re.sub(r"\s+", " ", v)


def rows(body, columns_of):
    """Yields (network or None, session, column index, {field: value}) for every cell."""
    net = None
    marks = [(m.start(), NETS[m.group(1)]) for m in re.finditer(r"\\textbf\{(Spectrogram ConvNet|TSD DNN)\}", body)]
    for m in re.finditer(r"\\begin\{tabular\}\[c\]\{@\{\}c@\{\}\}Session (\d)((?:\\\\ [^\\]+?)*)\\end\{tabular\} &(.*?)\\\\ \\(?:hline|midrule|bottomrule)",
                         body, re.S):
        for pos, n in marks:
            if pos < m.start():
                net = n
        names = ["mean"] + [FIELDS[f.strip()] for f in m.group(2).split("\\\\") if f.strip()]
        cells = re.findall(r"\\begin\{tabular\}\[c\]\{@\{\}c@\{\}\}(.*?)\\end\{tabular\}", m.group(3), re.S)
        assert len(cells) == columns_of, (m.group(1), len(cells))
        for i, c in enumerate(cells):
            values = [clean(v) for v in c.split("\\\\")]
            yield net, int(m.group(1)), i, dict(zip(names, values))


def line(group, row, f):
    cells = [f.get(k, "") for k in ("mean", "std", "rank", "h0", "dz")]
    if cells[0] == "N/A":  # a method the paper does not run on that session
        return None
    return ",".join([group, row] + cells)


def method_lines(tex, label, group_prefix):
    """The CSV lines of a table with the seven methods as rows, its groups named `<prefix> <net> session <s>`."""
    out = []
    for net, s, i, f in rows(table(tex, label), 7):
        l = line(f"{group_prefix} {net} session {s}", METHODS[i], f)
        if l:
            out.append(l)
    return out


def main():
    tex = open(sys.argv[1], encoding="utf-8").read()
    head = "group,row,mean,std,rank,h0,dz"
    out = ["# Côté-Allard et al., SCADANN paper, Tables \\label{comparison_DA_training_table_seven_gestures} and "
           "\\label{comparison_DA_training_table_Eleven_Gestures} (offline accuracy, Training Recordings; H0 of Holm's test "
           "against No Cal: 0 = rejected, p in brackets)", head]
    for g, label in (("7", "comparison_DA_training_table_seven_gestures"), ("11", "comparison_DA_training_table_Eleven_Gestures")):
        out += method_lines(tex, label, g)
    open("longterm3dc-offline.csv", "w", encoding="utf-8").write("\n".join(out) + "\n")
    out = ["# Côté-Allard et al., SCADANN paper, Tables \\label{comparison_DA_training_offline_test_online} (training: "
           "Training Recordings as unlabeled data), \\label{comparison_DA_training_online_test_online} (evaluation: the "
           "first Evaluation Recording) and \\label{comparisonRecalibrationAndRecal_SCADANN} (recalibration groups; H0 "
           "there compares the two); 11 gestures, tested on the second Evaluation Recording", head]
    for kind, label in (("training", "comparison_DA_training_offline_test_online"), ("evaluation", "comparison_DA_training_online_test_online")):
        out += method_lines(tex, label, kind)
    for _, s, i, f in rows(table(tex, "comparisonRecalibrationAndRecal_SCADANN"), 4):
        net = "convnet" if i < 2 else "tsd-dnn"
        l = line(f"recalibration {net} session {s}", ["recalibration", "recalibration-scadann"][i % 2], f)
        if l:
            out.append(l)
    open("longterm3dc-dynamic.csv", "w", encoding="utf-8").write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
