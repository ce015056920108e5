"""Merge distill_deploy.py runs of the same net over different starts (or houses) into one file, its
summary computed as distill_deploy.py computes it (distill_deploy.summarise) over all rows, plus the
total path shorter than the reference's and the counts of shorter and longer episodes.
Usage: distill_merge.py OUT.json RUN.json [RUN2.json ..]"""
import json
import sys

import numpy as np

from distill_deploy import summarise
from oi.utils.atomic import write_json

out, files = sys.argv[1], sys.argv[2:]
parts = [json.load(open(f)) for f in files]
rows = sorted((r for p in parts for r in p["rows"]), key=lambda r: (r["house"], r["start"]))
ok = [r for r in rows if r["success"]]
b, o = np.array([r["reference"] for r in ok]), np.array([r["path"] for r in ok])
first = parts[0]["summary"]
summary = {**summarise(rows, first["net"], first["margin"]), "merged_from": files,
           "total_shorter": float(1 - o.sum() / b.sum()),
           "shorter_longer_episodes": [int(np.sum(o < b)), int(np.sum(o > b))]}
write_json(out, {"summary": summary, "rows": rows})
print(json.dumps(summary))
