"""Re-run the report's own MATLAB code under GNU Octave and store the numbers the book quotes.

The report's code is public: https://github.com/liaojdl/MCEN90028_2020_SM1_Robotic_Systems, folder
``Assignment4_Matlab_[756560]`` (its ``TrajGen01.m`` sits in ``Assignment3_Matlab_AG[1]``). This script takes
a local clone of that repository, runs the computing part of its scripts under Octave, unchanged, and prints
and stores what the book attributes to that code:

* ``Task3_main.m`` (trajectory A, joint PID with G) and ``Task4_main.m`` (task-space PI on A), each run up
  to its plotting section (the first line starting ``%% response`` or ``timep =``; the rest only draws);
  their largest x, y and task errors against the cubic they follow, and the end of the code's trajectory B;
* ``rem(t, 0.01) == 0`` over the controller instants ``0:0.001:5`` (how often the code refreshes);
* ``findviapoint.m`` called as ``Task5_main.m`` calls it (from trajectory A's fixed start and goal, the fitted
  radius plus 0.025 m), with that script's choice of the lower candidate and its shift rule, for a few circles;
* ``circfit.m`` on a fixed set of points (it is the algebraic Kasa fit).

Task 5 itself cannot be re-run: its obstacle sensor ``sensor_t5`` is the course's and is not in the
repository. The clone's files are read, never copied into this repository.

Usage::

    git clone https://github.com/liaojdl/MCEN90028_2020_SM1_Robotic_Systems /tmp/report-code
    make report-octave CLONE=/tmp/report-code     # or: python tools/report_octave.py --clone /tmp/report-code

It needs GNU Octave with its symbolic package (Debian: ``apt-get install octave octave-symbolic``; the
code's ``TrajGen01.m`` and ``findviapoint.m`` use ``syms``). It writes ``book/report_octave.json``, the
table the reproduction page prints, and the transcript of Octave's output beside it
(``tests/data/report_octave_transcript.txt``), from which the tests check the parser.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REPOSITORY = "liaojdl/MCEN90028_2020_SM1_Robotic_Systems"
FOLDER = "Assignment4_Matlab_[756560]"
TRAJGEN_FOLDER = "Assignment3_Matlab_AG[1]"
NEEDED = (
    f"{FOLDER}/Task3_main.m",
    f"{FOLDER}/Task3_dynamics.m",
    f"{FOLDER}/Task4_main.m",
    f"{FOLDER}/Task4_dynamics.m",
    f"{FOLDER}/TrajVal01.m",
    f"{FOLDER}/ik2d2link.m",
    f"{FOLDER}/findviapoint.m",
    f"{FOLDER}/isincircle.m",
    f"{FOLDER}/circfit.m",
    f"{TRAJGEN_FOLDER}/TrajGen01.m",
)
TABLE = ROOT / "book" / "report_octave.json"
TRANSCRIPT = ROOT / "tests" / "data" / "report_octave_transcript.txt"
#: Circles (x, y, r in m) the code's via point is computed for: the reproduction page's example, Chapter 5's
#: "success" obstacle, one the path passes above and one it passes below.
VIA_CIRCLES = ((1.2, 0.55, 0.1), (1.41, 0.43, 0.15), (0.9, 0.3, 0.1), (1.5, 0.9, 0.1))
#: Where Octave's symbolic package differs from MATLAB's: ``(folder, file, text, replacement)``, applied to a
#: copy in a temporary folder, never to the clone. Octave does not convert a symbolic result assigned into a
#: double array (MATLAB does), so those right-hand sides are wrapped in ``double()``.
#: Nor does its ``sort`` of a symbolic array return the permutation, so that array is sorted as doubles.
OCTAVE_PATCHES = (
    (TRAJGEN_FOLDER, "TrajGen01.m", "SegmentCoeff(:,i) = Ax\\Xx;", "SegmentCoeff(:,i) = double(Ax\\Xx);"),
    (FOLDER, "findviapoint.m", "[~,idD] = sort(dD);", "[~,idD] = sort(double(dD));"),
)
MARK = "REPORT_OCTAVE"
_LINE = re.compile(rf"^{MARK} (\S+) (.*)$")


class SetupError(RuntimeError):
    """What is missing to run the report's code (no clone, no Octave): the message says what to do."""


def check_clone(clone: Path) -> None:
    """Refuse a path that is not a clone of the report's repository, naming the missing files."""
    if not clone.is_dir():
        raise SetupError(
            f"no clone of the report's repository at {clone}: clone it first, git clone https://github.com/{REPOSITORY} {clone}"
        )
    missing = [f for f in NEEDED if not (clone / f).is_file()]
    if missing:
        raise SetupError(f"{clone} is not a clone of {REPOSITORY}: missing {', '.join(missing)}")


def find_octave(octave: str) -> str:
    """The Octave executable, or a clear refusal."""
    path = shutil.which(octave)
    if path is None:
        raise SetupError(
            f"GNU Octave ({octave!r}) is not on the PATH: install it (Debian: apt-get install octave octave-symbolic)"
        )
    return path


def computing_part(script: str) -> str:
    """A main script up to its plotting section (the first line starting ``%% response`` or ``timep =``)."""
    lines = script.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("%% response") or line.startswith("timep ="):
            return "\n".join(lines[:i]) + "\n"
    raise SetupError("the script has no plotting section to stop at (is this the report's code?)")


def _driver(work: Path, clone: Path) -> str:
    """The Octave driver: our own lines around the clone's scripts, printing ``REPORT_OCTAVE key values``."""
    folder, trajgen = clone / FOLDER, clone / TRAJGEN_FOLDER
    for n in (3, 4):
        text = (folder / f"Task{n}_main.m").read_text(encoding="utf-8", errors="replace")
        (work / f"Task{n}_run.m").write_text(computing_part(text))
    # our helpers: out() prints one line; polyshape (Task3_main.m builds one for a figure) is not in Octave 7
    (work / "out.m").write_text(f"function out(key, v)\n  fprintf('{MARK} %s %s\\n', key, sprintf('%.10g ', v));\nend\n")
    (work / "polyshape.m").write_text("function s = polyshape(x, y)\n  s = struct('x', x, 'y', y);  % drawn only\nend\n")
    for sub, name, old, new in OCTAVE_PATCHES:
        text = (clone / sub / name).read_text(encoding="utf-8", errors="replace")
        if old not in text:
            raise SetupError(f"{sub}/{name} has no line {old!r} to adapt for Octave (is this the report's code?)")
        (work / name).write_text(text.replace(old, new))
    circles = ";".join(f"{x},{y},{r}" for x, y, r in VIA_CIRCLES)
    return f"""
pkg load symbolic
warning('off', 'all');
addpath('{folder}'); addpath('{trajgen}'); addpath('{work}');
more off
fprintf('{MARK} version %s\\n', version());
out('rem_count', sum(rem(0:0.001:5, 0.01) == 0));
% findviapoint as Task5_main.m calls it, with its choice of the lower candidate and its shift rule
C = [{circles}];
for i = 1:rows(C)
  [pD1, pD2] = findviapoint([0.71,1.08], [1.485,0.041], C(i, 1:2), C(i, 3) + 0.025);
  if pD1(2) < pD2(2), pDx = pD1; else, pDx = pD2; end
  if pDx(1) > C(i, 1) - C(i, 3), pDx(1) = C(i, 1) - C(i, 3) - 0.05; end
  fprintf('\\n');
  out(sprintf('via_%d', i), [C(i, :), pD1, pD2, pDx]);
end
% circfit on 30 points of a 20 degree arc of the circle (1.2, 0.6, 0.15), perturbed by 1 mm sin(7k)
k = 0:29; a = k*(20/29)*pi/180;
px = 1.2 + 0.15*cos(a) + 0.001*sin(7*k); py = 0.6 + 0.15*sin(a) + 0.001*cos(5*k);
[xc, yc, R] = circfit(px, py);
out('circfit', [xc, yc, R]);
% Task 3, trajectory A: the code's run, then its errors against the cubic it follows (at the same instants)
Task3_run
{_a_errors("task3")}
out('task3_A_q2_peak_deg', max(q2s)*180/pi);
out('task3_B_end', [XrefB(end), YrefB(end)]);
% Task 4, trajectory A (the script clears everything first)
Task4_run
{_a_errors("task4")}
"""


def _a_errors(task: str) -> str:
    """Octave lines that print a run's largest errors against trajectory A's cubic, at the instants the run has."""
    return f"""tt = time + dtPID;
xr = polyval(flip(XrefA_Coeff(:, 1)), tt); yr = polyval(flip(YrefA_Coeff(:, 1)), tt);
xe = L1*cos(q1s) + L2*cos(q1s + q2s); ye = L1*sin(q1s) + L2*sin(q1s + q2s);
out('{task}_A_max_x_error_mm', 1e3*max(abs(xe - xr)));
out('{task}_A_max_y_error_mm', 1e3*max(abs(ye - yr)));
out('{task}_A_max_error_mm', 1e3*max(hypot(xe - xr, ye - yr)));"""


def parse_transcript(text: str) -> dict:
    """The numbers of a transcript of Octave's output: ``{key: float or list of float}``, and ``octave``."""
    values: dict = {}
    for line in text.splitlines():
        m = _LINE.match(line.strip())
        if not m:
            continue
        key, rest = m.groups()
        if key == "version":
            values["octave"] = rest.strip()
            continue
        nums = [float(v) for v in rest.split()]
        values[key] = nums[0] if len(nums) == 1 else nums
    if "octave" not in values:
        raise SetupError("the transcript has no Octave version line: not a transcript of this script")
    return values


def table(values: dict, commit: str, note: str = "") -> dict:
    """The stored table: provenance and the numbers, named as the reproduction page prints them."""
    vias = []
    for i in range(1, len(VIA_CIRCLES) + 1):
        v = values[f"via_{i}"]
        vias.append({"circle": v[0:3], "candidates": [v[3:5], v[5:7]], "via": v[7:9]})
    return {
        "repository": f"https://github.com/{REPOSITORY}",
        "folder": FOLDER,
        "commit": commit,
        "octave": values["octave"],
        "command": "make report-octave CLONE=/path/to/clone",
        "note": note,
        "numbers": {k: v for k, v in values.items() if k != "octave" and not k.startswith("via_")},
        "via_points": vias,
    }


def _commit(clone: Path, given: str | None) -> str:
    if given:
        return given
    try:
        return subprocess.run(
            ["git", "-C", str(clone), "rev-parse", "HEAD"], capture_output=True, text=True, check=True
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        raise SetupError(f"{clone} is not a git clone: pass --commit HASH (the commit its files come from)") from None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--clone", type=Path, required=True, help="a local clone of the report's repository")
    ap.add_argument("--octave", default="octave", help="the Octave executable (default: octave)")
    ap.add_argument("--commit", help="the commit the clone's files come from (default: git rev-parse HEAD)")
    ap.add_argument("--note", default="", help="a line of provenance stored with the table (e.g. where the files came from)")
    ap.add_argument("--out", type=Path, default=TABLE, help=f"the stored table (default: {TABLE.relative_to(ROOT)})")
    ap.add_argument("--transcript", type=Path, default=TRANSCRIPT, help="where Octave's output is kept")
    a = ap.parse_args(argv)
    try:
        clone = a.clone.resolve()
        check_clone(clone)
        octave = find_octave(a.octave)
        commit = _commit(clone, a.commit)
        with tempfile.TemporaryDirectory() as tmp:
            work = Path(tmp)
            (work / "driver.m").write_text(_driver(work, clone))
            run = subprocess.run(
                [octave, "--no-gui", "--no-window-system", "--quiet", "--no-init-file", str(work / "driver.m")],
                capture_output=True,
                text=True,
                cwd=work,
            )
        # Octave may exit non-zero while its symbolic package's Python shuts down: what counts is a complete transcript
        if not all(
            f"{MARK} {key} " in run.stdout for key in ("version", "via_1", "task3_A_max_error_mm", "task4_A_max_error_mm")
        ):
            raise SetupError(f"Octave failed (exit {run.returncode}):\n{run.stdout[-3000:]}\n{run.stderr[-2000:]}")
        values = parse_transcript(run.stdout)
    except SetupError as e:
        print(f"report_octave: {e}", file=sys.stderr)
        return 2
    kept = "\n".join(line for line in run.stdout.splitlines() if line.startswith(MARK)) + "\n"
    a.transcript.parent.mkdir(parents=True, exist_ok=True)
    a.transcript.write_text(kept)
    result = table(values, commit, a.note)
    a.out.write_text(json.dumps(result, indent=1) + "\n")
    print(kept, end="")
    print(f"written {a.out} (commit {commit}, Octave {result['octave']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
