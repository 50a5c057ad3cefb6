"""Reads one of rflysat's flight ULogs with pyulog (PX4's own Python reader) and prints what it
saw as JSON, for tests/logs/logs_flight_ulog.rs to check against the flight's trace. Also
runs pyulog's ulog2csv on it. Exit 0 = read, 77 = pyulog missing, anything else = pyulog failed."""
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

try:
    from pyulog import ULog
except ImportError:
    print("pyulog is not installed")
    sys.exit(77)

path = sys.argv[1]
log = ULog(path)
out = {
    "start_timestamp": log.start_timestamp,
    "info": {k: str(v) for k, v in log.msg_info_dict.items()},
    "dropouts": len(log.dropouts),
    "messages": [[m.timestamp, m.log_level_str(), m.message] for m in log.logged_messages],
    "topics": {},
}
for d in log.data_list:
    fields = {}
    for name in d.data:
        if name == "timestamp":
            continue
        # NaN (a setpoint the mode does not have) as null: JSON has no NaN.
        fields[name] = [float(v) if math.isfinite(float(v)) else None for v in d.data[name]]
    out["topics"][d.name] = {
        "multi_id": d.multi_id,
        "timestamp": [int(t) for t in d.data["timestamp"]],
        "fields": fields,
    }

# ulog2csv, as a user would run it (its command, else its function): one CSV per topic.
with tempfile.TemporaryDirectory() as tmp:
    if shutil.which("ulog2csv"):
        r = subprocess.run(["ulog2csv", "-o", tmp, path], capture_output=True, text=True)
        out["ulog2csv_exit"] = r.returncode
    else:
        from pyulog.ulog2csv import convert_ulog2csv

        convert_ulog2csv(path, None, tmp, ",")
        out["ulog2csv_exit"] = 0
    out["ulog2csv_files"] = sorted(os.listdir(tmp))
print(json.dumps(out))
