# ruff: noqa: E501 - the cases are a table, one line each
"""The bad-input sweep of docs/bad-input.md: what a demanding new user tries, on every command.

    python benchmarks/bad_input_sweep.py [--quick] [--only PREFIX] > sweep.md

Runs each case in a fresh scratch folder under the system's temporary folder (never a system
path as an output: FIFOs, links and folders are made there), with this checkout's code (the
commands run as ``python -m cdi_plan.cli.NAME`` with ``PYTHONPATH`` set to the repository), and
prints a Markdown table: the case, the command, the exit status, standard error's line, and
``ok`` or ``DEFECT``. A case passes when the exit status is the one expected, standard error is
one line starting ``cdi-NAME:`` (for a failure), that line holds the expected words, and the
case's own check (an input or an old output left as it was, a link kept, ...) holds. Java is
hidden from a case by a ``PATH`` without it. ``--quick`` leaves out the 7 cases that train or adapt
(3 of the 5 minutes on 2 busy cores). Exit status: 0 no defect, 1 some.
"""

from __future__ import annotations

import argparse
import os
import shlex
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COMMANDS = {
    "learn-ops": "cdi_plan.cli.learn_ops", "walk": "cdi_plan.cli.walk",
    "eval": "cdi_plan.cli.evaluate", "plan": "cdi_plan.cli.plan", "world": "cdi_rl.cli.world",
    "rm": "cdi_rl.cli.rm", "train": "cdi_rl.cli.train", "adapt": "cdi_rl.cli.adapt",
    "experiment": "cdi_rl.cli.experiment",
}  # fmt: skip


@dataclass(frozen=True)
class Case:
    """One thing a user tries: ``cmd`` (shell, in the scratch folder) and what must happen.

    ``prep`` runs first; with ``signal``, ``cmd`` is one command (the shell becomes it), and
    ``signal`` is sent once ``ready`` (a shell test; ``$PID`` is the command's) holds.
    """

    id: str
    what: str
    cmd: str
    code: int
    says: str = ""
    check: str = ""
    signal: int | None = None
    ready: str = ""
    heavy: bool = False
    prep: str = ""
    logs: bool = False
    """Standard error also holds the command's progress log: the last line is the one judged."""


SETUP = r"""
cp "$ROOT/data/blocksworld.jsonl" bw.jsonl; cp bw.jsonl s.jsonl
cp "$ROOT/domains/blocksworld.pddl" d.pddl; cp "$ROOT/problems/blocksworld-p01.pddl" p.pddl
cp "$ROOT/problems/delivery.pddl" other.pddl
echo old > keep.pddl; echo '(define (domain x))' > t.pddl; ln -s t.pddl l.pddl
mkfifo ff; mkdir adir emptyrun; ln -s nodir/x.pddl dangle.pddl; ln -s loop1 loop2
ln -s loop2 loop1
printf '\xef\xbb\xbf' > bom.jsonl; cat bw.jsonl >> bom.jsonl
head -3 bw.jsonl > nu.jsonl; printf '{"state": {"(a \xff)": true}}\n' >> nu.jsonl
echo '{"state": {"(a)": 1e400}, "next_state": {}}' > big.jsonl
python3 -c "print('['*100000 + ']'*100000)" > deep.jsonl; cp deep.jsonl deep.json
echo '{"state": {"(a)": true}, "state": {"(b)": true}, "next_state": {}}' > dup.jsonl
echo '{"state": {"(a)": NaN}, "next_state": {"(a)": true}}' > nan.jsonl
: > empty.jsonl; head -c 100 bw.jsonl > cut.jsonl; head -c 3000 /dev/urandom > rand.bin
sed 's/:strips/:strips :durative-actions/' d.pddl > dur.pddl
sed 's/:strips/:strips :frobnicate/' d.pddl > unk.pddl
printf '(define (domain blocksworld)\n (:requirements :strips)\n (:predicates (on ?x ?y))\n (:action a :parameters (?x) :precondition (and (on ?x)) :effect (and (on ?x ?x))))\n' > arity.pddl
head -c 200 d.pddl > cut.pddl; cp d.pddl nu.pddl; printf '; \xff\n' >> nu.pddl
printf '\xef\xbb\xbf' > bom.pddl; cat d.pddl >> bom.pddl
python3 -c "print('('*200000)" > parens.pddl
"$PY" -m cdi_plan.cli.plan "$ROOT/domains/pickplace.pddl" "$ROOT/problems/pickplace.pddl" --json > plan.json
"$PY" -m cdi_rl.cli.rm --from-plan plan.json -o rm.json
printf '{\n  "format": "cdi-reward-machine/1",\n  "atoms": [],\n  "atoms": []\n}\n' > rmdup.json
sed 's/"format"/"x": 1e400, "format"/' rm.json > rmbig.json
sed 's/"format"/"x": NaN, "format"/' rm.json > rmnan.json
sed 's/"atoms"/"atomz"/' rm.json > rmkey.json
printf '[sac]\nlearning_rate = -1\n' > neglr.toml; printf '[sac]\nnet_arch = [64, -3]\n' > arch.toml
printf '[sac]\nlearning_rate = 1e400\n' > biglr.toml; printf '[sac]\nlearning_rate = nan\n' > nanlr.toml
printf '[sac]\nlerning_rate = 0.1\n' > typo.toml; printf 'seed = 1\nseed = 2\n' > dup.toml
printf '[sac]\n# caf\xe9\nlearning_rate = 0.001\n' > nu.toml
python3 -c "print('a = ' + '['*5000 + ']'*5000)" > deep.toml
printf 'name = "tiny"\nworlds = ["tabletop"]\nnovelties = ["locked"]\nmethods = ["sac"]\nseeds = 1\nbudget = 400\neval_every = 200\n' > ex.toml
sed 's/budget = 400/budget = -5/' ex.toml > exneg.toml; sed 's/seeds = 1/seeds = 1\nseedz = 2/' ex.toml > exkey.toml
mkdir trainrun; echo 'steps = 5' > trainrun/config.toml; echo x > junk.txt; mkdir junkrun; cp junk.txt junkrun/
"""

NOJAVA = 'env PATH="$BIN"'  # the commands alone: no java, no dot
_WRITING = "ls -l /proc/$PID/fd | grep -q '(deleted)'"  # its atomic output is open (O_TMPFILE)


def cases() -> list[Case]:
    """Return the sweep's cases."""
    refused = "not a regular file"
    return [
        # ---- outputs: what is replaced is respected (every command writes through one helper)
        Case("O01", "-o a symlink: its target written, the link kept", "cdi-learn-ops bw.jsonl -o l.pddl", 0,
             check="test -L l.pddl && grep -q 'domain learned' t.pddl"),
        Case("O02", "-o a FIFO", "cdi-learn-ops bw.jsonl -o ff", 2, "is a FIFO, " + refused, "test -p ff"),
        Case("O03", "-o a folder", "cdi-learn-ops bw.jsonl -o adir", 2, "is a folder"),
        Case("O04", "-o the input", "cdi-learn-ops s.jsonl -o s.jsonl", 2, "would destroy the input", "cmp s.jsonl bw.jsonl"),
        Case("O05", "-o the input through a link", "ln -s s.jsonl sl; cdi-learn-ops s.jsonl -o sl", 2, "is the input s.jsonl", "cmp s.jsonl bw.jsonl"),
        Case("O06", "-o in a missing folder", "cdi-learn-ops bw.jsonl -o nodir/x.pddl", 2, "the folder 'nodir' does not exist"),
        Case("O07", "--report a folder: -o not written either", "cdi-learn-ops bw.jsonl -o n.pddl --report adir", 2, "is a folder", "test ! -e n.pddl"),
        Case("O08", "-o and --report both '-'", "cdi-learn-ops bw.jsonl -o - --report -", 2, "cannot both be standard output"),
        Case("O09", "-o and --report one file", "cdi-learn-ops bw.jsonl -o r.x --report r.x", 2, "name the same file"),
        Case("O10", "the mode of the replaced file kept", "echo o > m.pddl; chmod 640 m.pddl; cdi-learn-ops bw.jsonl -o m.pddl", 0, check='test "$(stat -c %a m.pddl)" = 640'),
        Case("O11", "a new file gets the umask's mode", "umask 027; cdi-learn-ops bw.jsonl -o u.pddl", 0, check='test "$(stat -c %a u.pddl)" = 640'),
        Case("O12", "-o a symlink loop", "cdi-learn-ops bw.jsonl -o loop1", 2, "Too many levels of symbolic links"),
        Case("O13", "-o a dangling link into a missing folder", "cdi-learn-ops bw.jsonl -o dangle.pddl", 2, "the folder 'nodir' does not exist", "test -L dangle.pddl"),
        Case("O14", "-o a name ending in '/'", "cdi-learn-ops bw.jsonl -o out.pddl/", 2, "names a folder", "test ! -e out.pddl"),
        Case("O15", "-o ''", "cdi-learn-ops bw.jsonl -o ''", 2, "an empty name"),
        Case("O16", "-o under a file", "cdi-learn-ops bw.jsonl -o bw.jsonl/x", 2, "Not a directory", "cmp bw.jsonl s.jsonl"),
        Case("O17", "cdi-walk -o the domain", "cdi-walk d.pddl p.pddl -n 5 -o d.pddl", 2, "would destroy the input", 'cmp d.pddl "$ROOT/domains/blocksworld.pddl"'),
        Case("O18", "cdi-walk -o an extra --problem", "cp p.pddl p2.pddl; cdi-walk d.pddl p.pddl --problem p2.pddl -o p2.pddl -n 2", 2, "is the input p2.pddl"),
        Case("O19", "cdi-walk -o a FIFO", "cdi-walk d.pddl p.pddl -n 5 -o ff", 2, "is a FIFO"),
        Case("O20", "cdi-walk -o a symlink", "ln -s t.pddl lw; cdi-walk d.pddl p.pddl -n 5 -o lw", 0, check="test -L lw && grep -q next_state t.pddl"),
        Case("O21", "cdi-walk to '-' into a closed pipe", "cdi-walk d.pddl p.pddl -n 100000 | head -1 > o21.txt; exit ${PIPESTATUS[0]}", 141),
        Case("O22", "cdi-rm -o the machine", "cdi-rm rm.json -o rm.json", 2, "would destroy the input"),
        Case("O23", "cdi-rm -o in a missing folder", "cdi-rm rm.json -o nodir/x.dot", 2, "does not exist"),
        Case("O24", "cdi-rm --png a FIFO", "cdi-rm rm.json --png ff", 2, "is a FIFO"),
        Case("O25", "cdi-world --record a FIFO", "cdi-world --record ff", 2, "is a FIFO"),
        Case("O26", "cdi-world --record and --render one file", "cdi-world --record a.x --render a.x", 2, "name the same file"),
        Case("O27", "cdi-world --record - | cdi-learn-ops -", "cdi-world --novelty locked --oracle --record - --labelled 2>/dev/null | cdi-learn-ops - -o w.pddl", 0, check="grep -q reach_drop w.pddl"),
        Case("O28", "cdi-world --record '-' and --render '-'", "cdi-world --record - --render -", 2, "cannot both be standard output"),
        Case("O29", "cdi-train --out a file", "cdi-train --out junk.txt", 2, "is a file"),
        Case("O30", "cdi-train --out ''", "cdi-train --out ''", 2, "an empty name is not a folder"),
        Case("O32", "three writers of one output at once: one complete file", "for i in 1 2 3; do cdi-learn-ops bw.jsonl -o c.pddl 2>>c.log & done; wait", 0, check="grep -q '(:action unstack' c.pddl && test \"$(tail -c 2 c.pddl)\" = ')' && test $(wc -l < c.log) = 3"),
        Case("O31", "cdi-experiment --out a cdi-train run", "cdi-experiment ex.toml --out trainrun", 2, "holds a cdi-train or cdi-adapt run", "test ! -e trainrun/results.csv"),
        # ---- malformed transitions (JSONL)
        Case("J01", "a byte-order mark", "cdi-learn-ops bom.jsonl -o b.pddl", 0, check="grep -q unstack b.pddl"),
        Case("J02", "not UTF-8 on line 4: old output kept", "cdi-learn-ops nu.jsonl -o keep.pddl", 2, "nu.jsonl:4:16: not UTF-8 text: byte 0xff", 'test "$(cat keep.pddl)" = old'),
        Case("J03", "1e400", "cdi-learn-ops big.jsonl", 2, "big.jsonl:1:19: 1e400 is out of range"),
        Case("J04", "nesting 100,000 deep", "cdi-learn-ops deep.jsonl", 2, "deep.jsonl:1: not valid JSON: nested too deeply"),
        Case("J05", "a key given twice", "cdi-learn-ops dup.jsonl", 2, "dup.jsonl:1:26: the key 'state' appears twice"),
        Case("J06", "NaN", "cdi-learn-ops nan.jsonl", 2, "nan.jsonl:1:19: NaN is not a number"),
        Case("J07", "an empty file", "cdi-learn-ops empty.jsonl", 2, "holds no transitions"),
        Case("J08", "a line cut short", "cdi-learn-ops cut.jsonl", 2, "cut.jsonl:1:93: not valid JSON"),
        Case("J09", "random bytes", "cdi-learn-ops rand.bin", 2, "not UTF-8 text"),
        Case("J10", "a missing input", "cdi-learn-ops missing.jsonl", 2, "missing.jsonl: cannot read the file"),
        Case("J11", "a folder as input", "cdi-learn-ops adir", 2, "adir: cannot read the file"),
        Case("J12", "standard input '-'", "cdi-learn-ops - < bw.jsonl", 0),
        # ---- malformed PDDL: one validation path for cdi-plan, cdi-walk, cdi-eval
        Case("P01", "a byte-order mark", "cdi-plan bom.pddl p.pddl", 0),
        Case("P02", ":durative-actions (cdi-plan)", "cdi-plan dur.pddl p.pddl", 2, "dur.pddl:2:26: requirement ':durative-actions' is not supported"),
        Case("P03", ":durative-actions (cdi-walk)", "cdi-walk dur.pddl p.pddl -n 2", 2, "dur.pddl:2:26: requirement ':durative-actions'"),
        Case("P04", ":durative-actions (cdi-eval)", "cdi-eval dur.pddl d.pddl", 2, "dur.pddl:2:26: requirement ':durative-actions'"),
        Case("P05", "an unknown requirement", "cdi-plan unk.pddl p.pddl", 2, "requirement ':frobnicate' is not supported"),
        Case("P06", "a wrong arity (cdi-plan)", "cdi-plan arity.pddl p.pddl", 2, "arity.pddl:4:50: (on ?x) has 1 argument(s)"),
        Case("P07", "a wrong arity (cdi-walk)", "cdi-walk arity.pddl p.pddl -n 2", 2, "arity.pddl:4:50:"),
        Case("P08", "a wrong arity (cdi-eval)", "cdi-eval arity.pddl d.pddl", 2, "arity.pddl:4:50:"),
        Case("P09", "a problem of another domain (cdi-walk)", "cdi-walk d.pddl other.pddl -n 2", 2, "does not fit it"),
        Case("P10", "a problem of another domain (cdi-eval)", "cdi-eval d.pddl d.pddl --problems other.pddl", 2, "does not fit it"),
        Case("P11", "a file cut short", "cdi-plan cut.pddl p.pddl", 2, "unexpected end of file"),
        Case("P12", "not UTF-8", "cdi-plan nu.pddl p.pddl", 2, "not UTF-8 text: byte 0xff"),
        Case("P13", "200,000 open parentheses", "cdi-walk d.pddl parens.pddl -n 2", 2, "parens.pddl:1:2:"),
        Case("P14", "binary bytes as a domain", "cdi-plan rand.bin p.pddl", 2, "not UTF-8 text"),
        Case("P15", "the README: learn, then plan with the learned domain", 'cdi-learn-ops bw.jsonl -o learned.pddl && cdi-plan learned.pddl p.pddl', 0),
        # ---- bad numbers and options
        Case("N01", "cdi-plan --timeout inf", "cdi-plan d.pddl p.pddl --timeout inf", 2, "'inf' is not a number of seconds"),
        Case("N02", "cdi-plan --timeout nan", "cdi-plan d.pddl p.pddl --timeout nan", 2, "'nan' is not a number of seconds"),
        Case("N03", "cdi-plan --timeout 1e30", "cdi-plan d.pddl p.pddl --timeout 1e30", 2, "'1e30'"),
        Case("N04", "cdi-eval --timeout nan", "cdi-eval d.pddl d.pddl --problems p.pddl --timeout nan", 2, "'nan'"),
        Case("N05", "cdi-learn-ops --min-evidence -1", "cdi-learn-ops bw.jsonl --min-evidence -1", 2, "'-1' is not a number in"),
        Case("N06", "cdi-walk -n -1", "cdi-walk d.pddl p.pddl -n -1", 2, "-1 is not in the range"),
        Case("N07", "cdi-world --seed -1", "cdi-world --seed -1", 2, "-1 is not in the range"),
        Case("N08", "cdi-world --grid 1e400", "cdi-world --grid 1e400", 2, "is out of range"),
        Case("N09", "cdi-train --seed -1", "cdi-train --seed -1", 2, "-1 is not in the range"),
        Case("N10", "cdi-adapt --seed -1", "cdi-adapt --seed -1", 2, "-1 is not in the range"),
        Case("N11", "cdi-train --steps 0", "cdi-train --steps 0", 2, "0 is not in the range"),
        Case("N12", "cdi-experiment --workers 0", "cdi-experiment ex.toml --workers 0", 2, "0 is not in the range"),
        # ---- TOML configs and experiments
        Case("T01", "a negative sac.learning_rate, no folder made", "cdi-train --config neglr.toml --out t1", 2, "neglr.toml:2: sac.learning_rate must be positive", "test ! -e t1"),
        Case("T02", "a negative net_arch entry", "cdi-train --config arch.toml --out t2", 2, "arch.toml:2: sac.net_arch", "test ! -e t2"),
        Case("T03", "sac.learning_rate = 1e400", "cdi-train --config biglr.toml", 2, "biglr.toml:2: 'sac.learning_rate' must be a finite number"),
        Case("T04", "sac.learning_rate = nan", "cdi-train --config nanlr.toml", 2, "must be a finite number, not nan"),
        Case("T05", "a mistyped key", "cdi-train --config typo.toml", 2, "typo.toml:2: unknown key 'sac.lerning_rate'"),
        Case("T06", "a key given twice", "cdi-train --config dup.toml", 2, "dup.toml:2:"),
        Case("T07", "not UTF-8 (cdi-train)", "cdi-train --config nu.toml", 2, "nu.toml:2:6: not UTF-8 text: byte 0xe9"),
        Case("T08", "not UTF-8 (cdi-adapt)", "cdi-adapt --config nu.toml", 2, "nu.toml:2:6: not UTF-8"),
        Case("T09", "nesting 5,000 deep", "cdi-train --config deep.toml", 2, "nested too deeply"),
        Case("T10", "a negative learning rate (cdi-adapt)", "cdi-adapt --config neglr.toml --out a1", 2, "must be positive", "test ! -e a1"),
        Case("T11", "an experiment: a negative budget", "cdi-experiment exneg.toml --dry-run", 2, "exneg.toml:6: 'budget' must be a positive integer"),
        Case("T12", "an experiment: an unknown key", "cdi-experiment exkey.toml --dry-run", 2, "exkey.toml:6: unknown key 'seedz'"),
        Case("T13", "an experiment: not UTF-8", "cdi-experiment nu.toml", 2, "not UTF-8 text"),
        # ---- reward machines (cdi-rm)
        Case("R01", "a key given twice: its line and column", "cdi-rm rmdup.json", 2, "rmdup.json:4:3: the key 'atoms' appears twice"),
        Case("R02", "1e400 (in any key)", "cdi-rm rmbig.json", 2, "rmbig.json:2:8: 1e400 is out of range"),
        Case("R03", "NaN", "cdi-rm rmnan.json", 2, "rmnan.json:2:8: NaN is not a number"),
        Case("R04", "an unknown key", "cdi-rm rmkey.json", 2, "unknown key 'atomz'"),
        Case("R05", "nesting 100,000 deep", "cdi-rm deep.json", 2, "nested too deeply"),
        Case("R06", "binary bytes", "cdi-rm rand.bin", 2, "not UTF-8 text: byte"),
        Case("R07", "a plan read as a machine", "cdi-rm plan.json", 2, "not a reward machine"),
        Case("R08", "-h", "cdi-rm -h", 0),
        Case("R09", "--from-plan --dot to standard output", "cdi-rm --from-plan plan.json --dot | grep -q digraph", 0),
        Case("R10", "--png without Graphviz", f"{NOJAVA} cdi-rm rm.json --png x.png", 1, "needs Graphviz's 'dot'"),
        # ---- missing Java: one line, never a traceback; exit statuses that mean what they say
        Case("V01", "cdi-plan without Java (ENHSP run directly)", f"{NOJAVA} cdi-plan d.pddl p.pddl", 2, "Java is not on PATH"),
        Case("V02", "cdi-plan --planner up:enhsp without Java", f"{NOJAVA} cdi-plan d.pddl p.pddl --planner up:enhsp", 2, "Java is not on PATH"),
        Case("V03", "cdi-eval --problems without Java", f"{NOJAVA} cdi-eval d.pddl d.pddl --problems p.pddl", 2, "Java is not on PATH"),
        Case("V04", "cdi-adapt without Java", f"{NOJAVA} cdi-adapt --out v4 --steps 10", 2, "Java is not on PATH"),
        Case("V05", "cdi-plan --planner nope", "cdi-plan d.pddl p.pddl --planner nope", 2, "knows no engine 'nope'"),
        # ---- names, run folders and resume
        Case("F01", "cdi-world --novelty nope", "cdi-world --novelty nope", 2, "unknown novelty 'nope'; valid names"),
        Case("F02", "cdi-train --novelty base", "cdi-train --novelty base", 2, "breaks no operator"),
        Case("F03", "cdi-adapt --novelty locked,nope", "cdi-adapt --novelty locked,nope", 2, "unknown novelty 'nope'"),
        Case("F04", "cdi-train --resume, folder missing", "cdi-train --resume --out nothere", 2, "does not exist: there is no run to resume"),
        Case("F05", "cdi-train --resume, folder empty", "cdi-train --resume --out emptyrun", 2, "is empty: there is no run to resume"),
        Case("F06", "cdi-train --resume, no run in it", "cdi-train --resume --out junkrun", 2, "holds no run to resume"),
        Case("F07", "cdi-train over an earlier run", "cdi-train --out trainrun", 2, "holds an earlier run: go on with --resume"),
        Case("F08", "cdi-adapt --out an earlier run", "cdi-adapt --out trainrun", 2, "holds an earlier run: pass --overwrite"),
        Case("F09", "cdi-adapt --resume: refused, with the way on", "cdi-adapt --resume", 2, "a CDI run cannot be resumed part-way"),
        Case("F10", "cdi-adapt --knowledge: not a knowledge folder", "cdi-adapt --knowledge adir --out f10", 2, "not a knowledge folder"),
        # ---- help: defaults and exit statuses on every command
        *(Case(f"H{i:02}", f"cdi-{name} --help", f"cdi-{name} --help | tr -s ' \\n' ' ' | grep 'Exit status: 0' | grep -q '\\[default: '", 0)
          for i, name in enumerate(COMMANDS, 1)),
        # ---- signals: exit 130 / 143, one line, outputs kept, no temporary left
        Case("S01", "SIGINT during cdi-learn-ops: the old output kept", "cdi-learn-ops huge.jsonl -o keep.pddl", 130, "cdi-learn-ops: interrupted", 'test "$(cat keep.pddl)" = old && ! ls -a | grep -q cdi-', signal.SIGINT, "ls -l /proc/$PID/fd | grep -q huge.jsonl", prep="for i in $(seq 1200); do cat bw.jsonl; done > huge.jsonl"),
        Case("S02", "SIGTERM during cdi-walk", "cdi-walk d.pddl p.pddl -n 10000000 -o keep.pddl", 143, "cdi-walk: terminated", 'test "$(cat keep.pddl)" = old', signal.SIGTERM, _WRITING),
        Case("S03", "SIGINT during cdi-walk", "cdi-walk d.pddl p.pddl -n 10000000 -o keep.pddl", 130, "cdi-walk: interrupted", 'test "$(cat keep.pddl)" = old', signal.SIGINT, _WRITING),
        Case("S04", "SIGKILL during cdi-walk: no temporary left", "cdi-walk d.pddl p.pddl -n 10000000 -o keep.pddl", -9, "", 'test "$(cat keep.pddl)" = old && ! ls -a | grep -q cdi-', signal.SIGKILL, _WRITING),
        Case("S05", "SIGTERM during cdi-world --record", "cdi-world --episodes 500 --record r.jsonl", 143, "cdi-world: terminated", 'test "$(cat r.jsonl)" = old', signal.SIGTERM, _WRITING, prep="echo old > r.jsonl"),
        Case("S06", "SIGINT during cdi-plan (the JVM stopped)", 'cdi-plan "$ROOT/tests/fixtures/domains/depots/domain.pddl" "$ROOT/tests/fixtures/domains/depots/p03.pddl" --planner enhsp-opt', 130, "cdi-plan: interrupted", "", signal.SIGINT, "pgrep -x java -P $PID"),
        Case("S14", "SIGINT while cdi-eval solves (the planner stopped)", 'cdi-eval "$ROOT/tests/fixtures/domains/depots/domain.pddl" "$ROOT/tests/fixtures/domains/depots/domain.pddl" --problems "$ROOT/tests/fixtures/domains/depots/p03.pddl" --planner enhsp', 130, "cdi-eval: interrupted", "", signal.SIGINT, "pgrep -x java -P $PID"),
        Case("S07", "SIGINT during cdi-train: a checkpoint, the way on", "cdi-train --steps 20000 --out s7 --no-tensorboard", 130, "interrupted: checkpoint at step", "test -f s7/checkpoint/state.pt", signal.SIGINT, "test -s s7/transitions.jsonl", heavy=True),
        Case("S08", "cdi-train --resume of it", "cdi-train --steps 700 --out s7 --resume --no-tensorboard", 0, "", "test -f s7/summary.json", heavy=True),
        Case("S09", "SIGTERM during cdi-train: a checkpoint, the way on", "cdi-train --steps 20000 --out s9 --no-tensorboard", 143, "terminated: checkpoint at step", "test -f s9/checkpoint/state.pt", signal.SIGTERM, "test -s s9/transitions.jsonl", heavy=True),
        Case("S10", "SIGINT before cdi-train's first checkpoint", "cdi-train --steps 20000 --out s10 --no-tensorboard", 130, "no checkpoint yet", "", signal.SIGINT, "test -f s10/config.toml", heavy=True),
        Case("S11", "cdi-train --resume of it: from scratch", "cdi-train --steps 150 --out s10 --resume --no-tensorboard", 0, "", "test -f s10/summary.json", heavy=True),
        Case("S12", "SIGINT during cdi-adapt: the way on", "cdi-adapt --out s12 --novelty locked,lightoff", 130, "holds an incomplete run: run it again with --overwrite", "", signal.SIGINT, "test -d s12/locked", heavy=True),
        Case("S13", "SIGTERM during cdi-experiment: the way on", "cdi-experiment ex.toml --out s13", 143, "terminated: run the same command again to resume", "", signal.SIGTERM, "test -d s13/tabletop", heavy=True, logs=True),
    ]  # fmt: skip


def run_case(case: Case, scratch: Path, env: dict[str, str]) -> tuple[int, str, bool]:
    """Run ``case`` in ``scratch``; return its exit status, standard error and whether it passed."""
    if case.prep:
        subprocess.run(["bash", "-c", case.prep], cwd=scratch, env=env, check=True)
    proc = subprocess.Popen(
        ["bash", "-c", case.cmd], cwd=scratch, env=env, text=True,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )  # fmt: skip
    if case.signal is not None:  # bash ran one command by exec: proc.pid is the command's
        end = time.monotonic() + 300
        ready = {**env, "PID": str(proc.pid)}
        quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
        while subprocess.run(
            ["bash", "-c", case.ready], cwd=scratch, env=ready, **quiet
        ).returncode:
            if proc.poll() is not None or time.monotonic() > end:
                break
            time.sleep(0.1)
        proc.send_signal(case.signal)
    _, err = proc.communicate(timeout=900)
    code = proc.returncode
    judged = err.strip().splitlines()[-1:] if case.logs else err.splitlines()
    passed = code == case.code and case.says in err and (code in (0, 141, -9) or _one_line(judged))
    if case.check:
        passed &= subprocess.run(["bash", "-c", case.check], cwd=scratch, env=env).returncode == 0
    return code, err, passed


def _one_line(lines: list[str]) -> bool:
    return len(lines) == 1 and lines[0].startswith("cdi-") and ": " in lines[0]


def main() -> int:
    """Run the sweep; print the table; return 1 if a case failed."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="leave out the cases that train")
    parser.add_argument("--only", default="", help="run only the cases whose id starts so")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="cdi-sweep-") as folder:
        scratch, bin_dir = Path(folder) / "s", Path(folder) / "bin"
        scratch.mkdir()
        bin_dir.mkdir()
        for name, module in COMMANDS.items():
            wrapper = bin_dir / f"cdi-{name}"
            wrapper.write_text(
                f'#!/bin/bash\nexec {shlex.quote(sys.executable)} -m {module} "$@"\n'
            )
            wrapper.chmod(0o755)
        env = {**os.environ, "PYTHONPATH": str(ROOT), "ROOT": str(ROOT), "BIN": str(bin_dir),
               "PY": sys.executable, "PATH": f"{bin_dir}:{os.environ['PATH']}"}  # fmt: skip
        subprocess.run(["bash", "-c", SETUP], cwd=scratch, env=env, check=True)
        todo = [c for c in cases() if c.id.startswith(args.only) and not (args.quick and c.heavy)]
        print("| case | what | command | exit | standard error | |\n|---|---|---|---|---|---|")
        defects = 0
        for case in todo:
            code, err, passed = run_case(case, scratch, env)
            defects += not passed
            line = " ⏎ ".join(err.strip().splitlines())[:200].replace("|", "\\|")
            cmd, what = (t.replace("|", "\\|") for t in (case.cmd, case.what))
            print(f"| {case.id} | {what} | `{cmd}` | {code} | {line} | "
                  f"{'ok' if passed else 'DEFECT'} |", flush=True)  # fmt: skip
        print(f"\n{len(todo)} cases, {defects} defect(s)")
    return 1 if defects else 0


if __name__ == "__main__":
    sys.exit(main())
