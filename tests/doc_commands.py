#!/usr/bin/env python3
"""Every `pneuma-bake` command shown in README.md and docs/*.md, checked against the tool.

Usage: doc_commands.py PNEUMA_BAKE SOURCE_DIR WORK_DIR [--heavy]

Commands are taken from ```sh (or unlabelled) fenced blocks and from 4-space indented blocks; a trailing
backslash joins lines, a ` # ` starts a comment. Each command gets two checks:
  1. options: the tool's own `pneuma-bake COMMAND --help` (CLI11's parser, one line per option)
     must exit 0 and list every --option the doc line uses, so a renamed or removed option fails
     here; and docs/artists.md must name every option `pneuma-bake bake --help` lists;
  2. run: commands whose inputs the test can prepare in seconds are run for real, in order, in
     WORK_DIR (prepared inputs: a spirometer flow CSV, the golden model, a character reconstructed
     from it, a procedural clip). They must exit 0 and write the files they name with --out, and
     every glTF / GLB they write must pass the Khronos glTF Validator (scripts/validate-gltf.sh;
     where node/npm are missing or offline that is a skip, and under CI=true a failure).
Commands that need a learned corpus or the full body template (synth, render, learn, demo)
take minutes: by default they get the options check only; with --heavy (a separate CTest test, not
run in sanitizer builds) only they are run, each in a fresh folder of its own, with the inputs they
name prepared there (a small corpus for CORPUS/CORPUS_DIR, a body reconstructed from a model, baked
to a GLB, for my_body.glb, a learned model for my_model.pnml). They run exactly as written: no option is changed.
Usage synopses (lines with [optional] parts or a|b alternatives) get the options check only.
"""
import math
import os
import re
import shlex
import shutil
import subprocess
import sys
import time

HEAVY = {"synth", "render", "learn", "demo"}


def help_options(exe, name, cwd):
    """(exit code, help text, the set of --options that `pneuma-bake NAME --help` lists)."""
    r = subprocess.run([exe, name, "--help"], cwd=cwd, capture_output=True, text=True, timeout=60)
    names = set()
    for line in r.stdout.split("\n"):
        m = re.match(r"^  (?:-\w,)?(--[\w-]+)", line)
        if m:
            names.add(m.group(1))
    return r.returncode, r.stdout + r.stderr, names


def validate_gltf(src, files, failures, where):
    """Runs the Khronos glTF Validator on `files`; an error is a failure. A validator that
    cannot run (exit 77) is a skip, and under CI=true a failure (scripts/skip.sh)."""
    if not files:
        return 0
    cmd = ["bash", os.path.join(src, "scripts", "validate-gltf.sh")]
    if os.environ.get("PNEUMA_NPM_DIR"):
        cmd += ["--npm-dir", os.environ["PNEUMA_NPM_DIR"]]
    r = subprocess.run(cmd + sorted(files), capture_output=True, text=True, timeout=300)
    out = (r.stdout + r.stderr).strip()
    print(out)
    if r.returncode == 77:
        print(f"glTF validation skipped ({where}): {out}")
    elif r.returncode != 0:
        failures.append(f"{where}: the glTF Validator failed ({r.returncode}):\n{out}")
    return len(files)


def gltf_files(root):
    return [os.path.join(d, f) for d, _, fs in os.walk(root) for f in fs if f.endswith((".glb", ".gltf"))]


def extract(path):
    """(line number, command) for every pneuma-bake command in the file's shell blocks."""
    out = []
    lines = open(path, encoding="utf-8").read().split("\n")
    fenced = False
    fence_sh = False
    pending, pending_line = "", 0
    prev_blank = True
    for n, raw in enumerate(lines, 1):
        if raw.startswith("```"):
            if not fenced:
                fenced, fence_sh = True, raw.strip() in ("```", "```sh", "```bash", "```shell", "```console")
            else:
                fenced = False
            prev_blank = False
            continue
        in_block = (fenced and fence_sh) or (not fenced and raw.startswith("    ") and prev_blank_or_code(lines, n))
        prev_blank = raw.strip() == ""
        if not in_block:
            continue
        text = raw.strip()
        if pending:
            text = pending + " " + text
        else:
            pending_line = n
        if text.endswith("\\"):
            pending = text[:-1].rstrip()
            continue
        pending = ""
        text = re.split(r"\s#\s", " " + text, maxsplit=1)[0].strip()
        first = text.split(" ", 1)[0]
        if first == "pneuma-bake" or first.endswith("/pneuma-bake"):
            out.append((pending_line, text))
    return out


def prev_blank_or_code(lines, n):
    """An indented line is code when the block it is in starts after a blank line (Markdown)."""
    i = n - 2
    while i >= 0 and lines[i].startswith("    "):
        i -= 1
    return i < 0 or lines[i].strip() == ""


def write_flow_csv(path):
    """60 s of spirometer flow at 100 Hz: 15 breaths/min, 0.5 L tidal volume. Inspiration is a
    half sine over 1.5 s, expiration a passive exponential decay (tau 0.5 s, so the signal dwells
    at its end-expiratory side), plus a small sensor offset and noise."""
    with open(path, "w") as f:
        f.write("time_s,flow (L/s)\n")
        period, ti, vt, tau = 4.0, 1.5, 0.5, 0.5
        for i in range(6000):
            t = i / 100.0
            ph = t % period
            if ph < ti:
                flow = vt * math.pi / (2 * ti) * math.sin(math.pi * ph / ti)
            else:
                flow = -vt / tau * math.exp(-(ph - ti) / tau) / (1 - math.exp(-(period - ti) / tau))
            f.write(f"{t:.2f},{flow + 0.01 + 0.004 * math.sin(37.0 * t):.5f}\n")


def write_belts_csv(path):
    """60 s of two respiration belts at 50 Hz (arbitrary units), the rib cage leading slightly."""
    with open(path, "w") as f:
        f.write("time_s,ribcage,abdomen\n")
        for i in range(3000):
            t = i / 50.0
            ph = 2 * math.pi * t / 4.2
            f.write(f"{t:.2f},{2.0 + 0.8 * math.sin(ph):.4f},{1.5 + 0.4 * math.sin(ph - 0.2):.4f}\n")


def run_heavy(exe, src, work, commands):
    """Runs the synth / render / learn / demo commands of the docs, each in its own folder."""
    def tool(args, cwd, timeout=900):
        return subprocess.run([exe] + args, cwd=cwd, capture_output=True, text=True, timeout=timeout)

    def prepare(args, what):
        r = tool(args, work)
        if r.returncode != 0:
            sys.exit(f"preparing {what}: pneuma-bake {' '.join(args)} failed ({r.returncode}):\n{r.stderr}")

    # Shared inputs: a small corpus and the model learned from it, and a closed A-pose body in the
    # template's topology reconstructed from that model.
    prepare(["synth", "--subjects", "4", "--scans-per-trial", "4", "--seed", "3", "--quiet", "--out", "small_corpus"],
            "a small corpus")
    prepare(["learn", "small_corpus", "--out", "small_model.pnml", "--quiet"], "a learned model")
    prepare(["reconstruct", "--model", "small_model.pnml", "--s", "0.5", "--v", "0", "--out", "body.obj"], "a body")
    prepare(["bake", "--model", "small_model.pnml", "--character", "body.obj", "--out", "body.pnb", "--gltf", "body.glb"],
            "the body as a GLB")
    inputs = {"CORPUS": "small_corpus", "CORPUS_DIR": "small_corpus", "corpus": "small_corpus",
              "my_body.glb": "body.glb", "my_model.pnml": "small_model.pnml"}
    failures, ran = [], 0
    validated = validate_gltf(src, gltf_files(work), failures, "the prepared body.glb (bake --gltf)")
    for n, (where, words) in enumerate(commands):
        cwd = os.path.join(work, f"cmd{n:02d}")
        os.makedirs(cwd)
        outs = {words[i + 1] for i, w in enumerate(words[:-1]) if w in ("--out", "--report")}
        for name in words[2:]:
            if name in inputs and name not in outs:
                os.symlink(os.path.join(work, inputs[name]), os.path.join(cwd, name))
        t0 = time.monotonic()
        r = tool(words[1:], cwd)
        ran += 1
        print(f"run      {where}: {' '.join(words)}   ({time.monotonic() - t0:.1f} s)", flush=True)
        if r.returncode != 0:
            failures.append(f"{where}: exit {r.returncode}: {' '.join(words)}\n{r.stderr.strip()}")
            continue
        for o in outs:
            if not os.path.exists(os.path.join(cwd, o)):
                failures.append(f"{where}: did not write {o}: {' '.join(words)}")
        validated += validate_gltf(src, gltf_files(cwd), failures, where)
        shutil.rmtree(cwd, ignore_errors=True)  # paper-scale corpora are hundreds of MB
    print(f"doc commands (heavy): {ran} run, {validated} glTF files validated, {len(failures)} failures")
    for f in failures:
        print("FAIL " + f)
    return 1 if failures or ran == 0 else 0


def main():
    exe, src, work = sys.argv[1], sys.argv[2], sys.argv[3]
    heavy = len(sys.argv) > 4 and sys.argv[4] == "--heavy"
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    docs = [os.path.join(src, "README.md")] + sorted(
        os.path.join(src, "docs", f) for f in os.listdir(os.path.join(src, "docs")) if f.endswith(".md"))

    if heavy:
        commands = []
        for doc in docs:
            for line, cmd in extract(doc):
                words = shlex.split(cmd)
                synopsis = "[" in cmd or any("|" in w for w in words)
                if len(words) >= 2 and words[1] in HEAVY and not synopsis:
                    commands.append((f"{os.path.relpath(doc, src)}:{line}", words))
        return run_heavy(exe, src, work, commands)

    def tool(args, check=True):
        r = subprocess.run([exe] + args, cwd=work, capture_output=True, text=True, timeout=120)
        if check and r.returncode != 0:
            sys.exit(f"preparing inputs: pneuma-bake {' '.join(args)} failed ({r.returncode}):\n{r.stderr}")
        return r

    # Inputs the doc commands refer to.
    write_flow_csv(os.path.join(work, "session3.csv"))
    write_belts_csv(os.path.join(work, "belts.csv"))
    shutil.copy(os.path.join(src, "tests", "data", "golden_v1.pnml"), os.path.join(work, "model.pnml"))
    tool(["reconstruct", "--model", "model.pnml", "--s", "0.5", "--v", "0", "--out", "hero.obj"])
    tool(["breath", "--state", "rest", "--seconds", "20", "--out", "breath.pnc"])
    with open(os.path.join(work, "biped_map.json"), "w") as f:
        f.write('{"hips": "Bip01 Pelvis", "spine": "Bip01 Spine", "neck": "Bip01 Neck", "head": "Bip01 Head"}\n')
    substitute = {"hero.glb": "hero.obj"}  # the doc's character, reconstructed from the golden model

    failures, ran, checked = [], 0, 0
    helps = {}
    for doc in docs:
        for line, cmd in extract(doc):
            where = f"{os.path.relpath(doc, src)}:{line}"
            try:
                words = shlex.split(cmd)
            except ValueError as e:
                failures.append(f"{where}: not a valid shell command ({e}): {cmd}")
                continue
            if len(words) < 2:
                failures.append(f"{where}: no command: {cmd}")
                continue
            name = words[1]
            # 1. Options: `pneuma-bake NAME --help` lists every option used.
            if name not in helps:
                helps[name] = help_options(exe, name, work)
            code, text, options = helps[name]
            checked += 1
            if code != 0 or "unknown command" in text:
                failures.append(f"{where}: '{name}' is not a pneuma-bake command (--help: exit {code}): {cmd}")
                continue
            for w in words[2:]:
                if w.startswith("--") and w.split("=", 1)[0] not in options:
                    failures.append(f"{where}: option {w} is not in `pneuma-bake {name} --help`: {cmd}")
            synopsis = "[" in cmd or any("|" in w for w in words)
            if synopsis or name in HEAVY:
                print(f"options  {where}: {cmd}")
                continue
            # 2. Run it for real.
            args = [substitute.get(w, w) for w in words[1:]]
            r = tool(args, check=False)
            ran += 1
            print(f"run      {where}: {cmd}")
            if r.returncode != 0:
                failures.append(f"{where}: exit {r.returncode}: {cmd}\n{r.stderr.strip()}")
                continue
            for i, w in enumerate(args[:-1]):
                if w == "--out" and not os.path.exists(os.path.join(work, args[i + 1])):
                    failures.append(f"{where}: did not write {args[i + 1]}: {cmd}")
    # The technical artists' guide names every bake option.
    code, text, options = help_options(exe, "bake", work)
    guide = open(os.path.join(src, "docs", "artists.md"), encoding="utf-8").read()
    if code != 0 or len(options) < 10:
        failures.append(f"pneuma-bake bake --help: exit {code}, {len(options)} options:\n{text}")
    for o in sorted(options - {"--help"}):
        if not re.search(re.escape(o) + r"(?![\w-])", guide):
            failures.append(f"docs/artists.md: the bake option {o} (pneuma-bake bake --help) is not described")
    # Every glTF / GLB the run commands wrote, through the Khronos validator.
    validated = validate_gltf(src, gltf_files(work), failures, "the doc commands' glTF output")
    print(f"doc commands: {checked} options-checked, {ran} run, {validated} glTF files validated, {len(failures)} failures")
    for f in failures:
        print("FAIL " + f)
    return 1 if failures or checked == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
