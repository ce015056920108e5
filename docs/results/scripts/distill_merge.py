import json, sys
import numpy as np
from oi.experiments.studies.explorers import paired_reduction
from oi.explorers.methods import METHODS
from oi.utils.atomic import write_json
out, files = sys.argv[1], sys.argv[2:]
parts = [json.load(open(f)) for f in files]
rows = sorted((r for p in parts for r in p["rows"]), key=lambda r: (r["house"], r["start"]))
ok = [r for r in rows if r["success"]]
b, o = np.array([r["reference"] for r in ok]), np.array([r["path"] for r in ok])
picks = np.sum([r["picks"] for r in rows], axis=0)
s0 = parts[0]["summary"]
summary = {"net": s0["net"], "margin": s0["margin"], "episodes": len(rows), "success": len(ok) / len(rows),
           "collisions": sum(r["collisions"] for r in rows),
           "seconds_per_episode": float(np.median([r["seconds"] for r in rows])),
           "reference_seconds_per_episode": float(np.median([r["reference_seconds"] for r in rows])),
           "departs": float(1 - picks[0] / picks.sum()), "picks": dict(zip(METHODS, picks.tolist(), strict=True)),
           "reduction": paired_reduction(b, o, np.random.default_rng(0)), "merged_from": files,
           "total_shorter": float(1 - o.sum() / b.sum()),
           "shorter_longer_episodes": [int(np.sum(o < b)), int(np.sum(o > b))]}
write_json(out, {"summary": summary, "rows": rows})
print(json.dumps(summary))
