"""Reads rflysat's junit.xml with junitparser (an independent JUnit implementation) and
checks what CI reporters will see. Exit 0 = ok, 1 = mismatch, 77 = junitparser missing."""
import sys

try:
    from junitparser import JUnitXml, Failure, Error
except ImportError:
    print("junitparser is not installed")
    sys.exit(77)

xml = JUnitXml.fromfile(sys.argv[1])
suites = list(xml)
names = [s.name for s in suites]
cases = {c.name: (s, c) for s in suites for c in s}
problems = []

def check(cond, what):
    if not cond:
        problems.append(what)

check(names == ["synthetic-rt.fs-x200", "synthetic-rt.fs-x450", "synthetic-rt.campaign"], f"suites {names}")
# 6 cases, and the selected case the run did not fly: a failing `run:not_run` test case.
check(sum(s.tests for s in suites) == 7, "7 tests")
check(sum(s.failures for s in suites) == 3, "3 failures")
check(sum(s.errors for s in suites) == 2, "2 errors")
_, rt2 = cases["RT002"]
fail = [r for r in rt2.result if isinstance(r, Failure)]
check(len(fail) == 1, "RT002 has one failure element")
if fail:
    check(fail[0].message.startswith("min_safety_score:"), f"message {fail[0].message!r}")
    check(fail[0].type == "min_safety_score", f"type {fail[0].type!r}")
    check(len(fail[0].text.strip().splitlines()) == 4, "four gate lines")
check(rt2.classname == "synthetic-rt.fs-x200", f"classname {rt2.classname!r}")
check("fall descent" in (rt2.system_out or ""), "RT002 system-out has the fall event")
_, rt4 = cases["RT004"]
check(any(isinstance(r, Error) for r in rt4.result), "RT004 is an error")
_, not_run = cases["run:not_run"]
check(any(isinstance(r, Failure) for r in not_run.result), "run:not_run fails")
_, rt1 = cases["RT001"]
check(rt1.is_passed, "RT001 passed")

if problems:
    print("junitparser disagrees:", *problems, sep="\n  ")
    sys.exit(1)
print("junitparser: ok", len(cases), "cases")
