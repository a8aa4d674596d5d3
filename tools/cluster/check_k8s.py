"""The Kubernetes recipe of tools/cluster, checked without a cluster (check-k8s.sh runs it).

1. k8s-batch.yaml, k8s-merge.yaml and the Dockerfile agree: one Job per file, an Indexed batch
   whose SALTUS_SHARDS is its completions, the same image, claim, mount, user and manifest, the
   binary on PATH in the image, every file the image copies present in the repository.
2. The commands run as written, with the built binary as `saltus` and /data a scratch folder
   holding tools/cluster/demo-missions.toml: every pod but one, the merge (which must fail
   naming that shard), the missing pod, a retried pod (nothing twice), a pod without
   SALTUS_SHARDS (which must fail), and the merge again, against an unsharded run.

Prints a line per check and exits 1 if any fails.
"""

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile

import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
failures = []


def check(ok, what):
    print(("ok: " if ok else "FAIL: ") + what)
    if not ok:
        failures.append(what)
    return ok


def job(name):
    with open(os.path.join(HERE, name)) as f:
        docs = [d for d in yaml.safe_load_all(f) if d is not None]
    check(len(docs) == 1 and docs[0].get("kind") == "Job", f"{name} is one Job")
    return docs[0]


def container(j):
    return j["spec"]["template"]["spec"]["containers"][0]


def shell(j):
    c = container(j)
    check(c["command"] == ["sh", "-c"] and len(c["args"]) == 1, "the command is one sh -c line")
    return c["args"][0]


def dockerfile():
    with open(os.path.join(HERE, "Dockerfile")) as f:
        lines = [l.strip() for l in f if l.strip() and not l.lstrip().startswith("#")]
    stages = [l for l in lines if l.startswith("FROM ")]
    check(len(stages) == 2 and stages[0].endswith(" AS build"), "Dockerfile: two stages, build first")
    check("RUN cargo build --release --locked" in lines, "Dockerfile: builds the release binary, locked")
    copies = [l.split() for l in lines if l.startswith("COPY --from=build ")]
    for _, _, src, dst in copies:
        path = os.path.relpath(src, "/src")
        check(path.startswith("target/") or os.path.exists(os.path.join(REPO, path)),
              f"Dockerfile: {path} exists in the repository")
    binary = [dst for _, _, src, dst in copies if src.endswith("/target/release/saltus")]
    check(binary == ["/usr/local/bin/saltus"], "Dockerfile: the binary is /usr/local/bin/saltus, on PATH")
    user = [l.split()[1] for l in lines if l.startswith("USER ")]
    return user[-1] if user else None


def run(command, env, expect, what):
    p = subprocess.run(["sh", "-c", command], env=env, capture_output=True, text=True)
    check(p.returncode == expect, f"{what}: exit {p.returncode} (expected {expect})"
          + ("" if p.returncode == expect else "\n" + p.stderr))
    return p


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--saltus", required=True)
    args = ap.parse_args()
    batch, merge = job("k8s-batch.yaml"), job("k8s-merge.yaml")
    spec = batch["spec"]
    check(spec.get("completionMode") == "Indexed", "the batch is an Indexed Job")
    env = {e["name"]: e.get("value") for e in container(batch).get("env", [])}
    shards = int(env.get("SALTUS_SHARDS", "0"))
    check(shards == spec["completions"], f"SALTUS_SHARDS = {shards} is the Job's completions")
    check(merge["spec"].get("backoffLimit") == 0, "the merge is not retried")
    check(container(batch)["image"] == container(merge)["image"], "the two Jobs use the same image")
    pods = [j["spec"]["template"]["spec"] for j in (batch, merge)]
    check(pods[0]["volumes"] == pods[1]["volumes"], "the two Jobs mount the same claim")
    check(container(batch)["volumeMounts"] == container(merge)["volumeMounts"], "at the same place")
    mount = container(batch)["volumeMounts"][0]["mountPath"]
    user = dockerfile()
    ctx = pods[0]["securityContext"]
    check(user == f"{ctx['runAsUser']}:{ctx['runAsGroup']}" and pods[1]["securityContext"] == ctx,
          f"the pods run as the image's user {user}")
    b, m = shell(batch), shell(merge)
    manifest = re.search(r"saltus batch (\S+)", b).group(1)
    check(re.search(r"--manifest (\S+)", m).group(1) == manifest, f"the merge checks against {manifest}")
    check(manifest.startswith(mount + "/") and "--resume" in b, "the batch reads the volume and resumes")

    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "data")
        os.makedirs(os.path.join(tmp, "bin"))
        os.makedirs(data)
        os.symlink(os.path.abspath(args.saltus), os.path.join(tmp, "bin", "saltus"))
        with open(os.path.join(HERE, "demo-missions.toml")) as f:
            text = f.read().replace('"../../', f'"{REPO}/')
        with open(manifest.replace(mount, data), "w") as f:
            f.write(text)
        base = dict(os.environ, PATH=os.path.join(tmp, "bin") + os.pathsep + os.environ["PATH"])
        local = lambda c: c.replace(mount + "/", data + "/")
        pod = lambda i, extra=None: dict(base, JOB_COMPLETION_INDEX=str(i), **(env if extra is None else extra))
        late = shards // 3
        for i in range(shards):
            if i != late:
                run(local(b), pod(i), 0, f"pod {i}")
        p = run(local(m), base, 2, f"the merge without pod {late}")
        check(f"shard {late}/{shards}: " in p.stderr, f"the failed merge names shard {late}/{shards}")
        run(local(b), pod(late), 0, f"pod {late}, late")
        run(local(b), pod(late), 0, f"pod {late} retried")
        run(local(b), pod(1, {}), 2, "a pod without SALTUS_SHARDS")
        run(local(m), base, 0, "the merge")
        out = os.path.join(data, "results")
        with open(os.path.join(out, "results.jsonl")) as f:
            got = [json.loads(l) for l in f]
        ref = os.path.join(tmp, "all.jsonl")
        subprocess.run([args.saltus, "batch", manifest.replace(mount, data), "--out", ref],
                       capture_output=True, check=True)
        with open(ref) as f:
            want = {l["id"]: (l["status"], l["hop_count"]) for l in map(json.loads, f)}
        check({l["id"]: (l["status"], l["hop_count"]) for l in got} == want and len(got) == len(want),
              f"the merged {len(got)} missions are the unsharded run's, each once")
        check(os.path.getsize(os.path.join(out, "results.svg")) > 0, "the merge drew results.svg")
    if failures:
        print(f"{len(failures)} check(s) failed", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
