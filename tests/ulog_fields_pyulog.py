"""Prints chosen fields of a ULog as pyulog (PX4's own Python reader) decodes them, for
tests/logs/logs_common/pyulog_fields.rs to compare with rflysat's reader.

    python3 tests/ulog_fields_pyulog.py FILE.ulg TOPIC:FIELD,FIELD ...

One line per topic (instance 0) and field, `timestamp` first: `TOPIC FIELD V V V ...` with
each value as Python's repr of the float (exact for the f32/f64/integer fields of a ULog).
Exit 0 = read, 77 = pyulog missing, anything else = pyulog failed."""
import sys

try:
    from pyulog import ULog
except ImportError:
    print("pyulog is not installed")
    sys.exit(77)

path = sys.argv[1]
wanted = {}
for arg in sys.argv[2:]:
    topic, fields = arg.split(":", 1)
    wanted[topic] = fields.split(",")
log = ULog(path, list(wanted))
for d in log.data_list:
    if d.multi_id != 0 or d.name not in wanted:
        continue
    for field in ["timestamp"] + wanted[d.name]:
        if field in d.data:
            values = " ".join(repr(float(v)) for v in d.data[field])
            print(f"{d.name} {field} {values}")
