"""Runs the `study` process of a powderbed service through OWSLib (tests/server/ogc_study.rs).

Usage: owslib_study.py URL STUDY_JSON. Prints one JSON object: the process ids OWSLib
lists, the study process's input names, the final status document and the table's CSV.

OWSLib discovers the processes (`Processes.processes()`, `.process(id)`). Debian 12's
OWSLib (0.27) has no `execute`, so the execute request, the polling of the status at the
201's Location and the results are plain HTTP with `requests` (OWSLib's own dependency),
following the links of the documents as an OGC API - Processes client does.
"""

import json
import sys
import time

import requests
from owslib.ogcapi.processes import Processes

url, study = sys.argv[1], json.loads(sys.argv[2])
api = Processes(url)
listed = api.processes()
listed = listed["processes"] if isinstance(listed, dict) else listed
ids = [p["id"] for p in listed]
description = api.process("study")
execute = next(
    l["href"] for l in description["links"] if l["rel"].endswith("/execute")
)
r = requests.post(
    url + execute,
    json={"inputs": study, "response": "document"},
    headers={"Prefer": "respond-async"},
    timeout=30,
)
assert r.status_code == 201, (r.status_code, r.text)
location = r.headers["Location"]
deadline = time.time() + 300
while True:
    status = requests.get(url + location, timeout=30).json()
    if status["status"] in ("successful", "failed", "dismissed") or time.time() > deadline:
        break
    time.sleep(0.2)
results = next(l["href"] for l in status["links"] if l["rel"] == "results")
index = requests.get(url + results, timeout=30).json()
csv_href = next(l["href"] for l in index["links"] if l["href"].endswith("/study.csv"))
csv = requests.get(url + csv_href, timeout=30).text
print(json.dumps({"ids": ids, "inputs": sorted(description["inputs"]), "status": status,
                  "csv": csv}))
