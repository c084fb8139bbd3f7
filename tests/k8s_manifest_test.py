#!/usr/bin/env python3
"""docker/k8s/sweep-job.yaml: parsed as YAML, consistent with the Dockerfile and
compose.yaml (image, program, user, volume), and its arguments run through the real
hapticsim shard by shard, merged by the manifest's own merge command: the result equals
the unsharded sweep byte for byte.

usage: k8s_manifest_test.py HAPTICSIM REPO_ROOT
"""
import os
import re
import shlex
import subprocess
import sys
import tempfile

import yaml

hapticsim, root = sys.argv[1], sys.argv[2]
docs = list(yaml.safe_load_all(open(os.path.join(root, "docker", "k8s", "sweep-job.yaml"))))
kinds = {d["kind"]: d for d in docs}
assert set(kinds) == {"PersistentVolumeClaim", "Job", "CronJob"}, kinds.keys()
job = kinds["Job"]["spec"]
pod = job["template"]["spec"]
(container,) = pod["containers"]
env = {e["name"]: e for e in container["env"]}

# An Indexed Job whose shard count is its completions.
assert job["completionMode"] == "Indexed"
n = job["completions"]
assert env["HAPTICS_SWEEP_SHARDS"]["value"] == str(n), (env["HAPTICS_SWEEP_SHARDS"], n)
assert 1 <= job["parallelism"] <= n
assert pod["restartPolicy"] == "Never"
assert env["SHARD_INDEX"]["valueFrom"]["fieldRef"]["fieldPath"] == \
    "metadata.annotations['batch.kubernetes.io/job-completion-index']"

# The image compose.yaml builds from the Dockerfile, the program the Dockerfile copies
# in, its user, and a volume the results go to.
compose = yaml.safe_load(open(os.path.join(root, "docker", "compose.yaml")))
service = compose["services"]["haptic-server"]
assert service["build"]["dockerfile"] == "docker/Dockerfile"
dockerfile = open(os.path.join(root, "docker", "Dockerfile")).read()
runtime = dockerfile[dockerfile.rindex("\nFROM "):]  # the last stage is the image
uid = re.search(r"useradd .*--uid (\d+)", runtime).group(1)
merge = kinds["CronJob"]["spec"]["jobTemplate"]["spec"]["template"]["spec"]
assert kinds["CronJob"]["spec"]["suspend"] is True
for spec in (pod, merge):
    (c,) = spec["containers"]
    assert c["image"] == service["image"], (c["image"], service["image"])
    assert spec["securityContext"]["runAsUser"] == int(uid) and spec["securityContext"]["runAsNonRoot"]
    (mount,) = c["volumeMounts"]
    (volume,) = spec["volumes"]
    assert mount["name"] == volume["name"] and mount["mountPath"] == "/sweeps"
    assert volume["persistentVolumeClaim"]["claimName"] == kinds["PersistentVolumeClaim"]["metadata"]["name"]
program = container["command"][0]
assert re.search(r"^COPY --from=build /src/build/cli/hapticsim " + re.escape(program) + "$", runtime, re.M), program
assert re.search(r"--target [^\n]*\bhapticsim\b", dockerfile), "the Dockerfile does not build hapticsim"
args = container["args"]
assert args[0] == "sweep" and "--shard-from-env" in args
out = args[args.index("--out") + 1]
assert out.startswith("/sweeps/") and "$(SHARD_INDEX)" in out

# The manifest's arguments, with Kubernetes' $(VAR) expansion and a temporary directory
# for the volume: N shards, the merge command, against the unsharded sweep.
with tempfile.TemporaryDirectory() as tmp:
    volume = os.path.join(tmp, "sweeps")
    os.mkdir(volume)
    local = lambda a: a.replace("/sweeps", volume)
    for i in range(n):
        pod_env = {**os.environ, "JOB_COMPLETION_INDEX": str(i), "SHARD_INDEX": str(i),
                   "HAPTICS_SWEEP_SHARDS": env["HAPTICS_SWEEP_SHARDS"]["value"]}
        expanded = [local(re.sub(r"\$\((\w+)\)", lambda m: pod_env[m.group(1)], a)) for a in args]
        subprocess.run([hapticsim, *expanded], env=pod_env, check=True, timeout=300)
    files = sorted(os.listdir(volume))
    assert files == sorted(f"shard-{i}.csv" for i in range(n)), files
    (merge_container,) = merge["containers"]
    shell, flag, script = merge_container["command"]
    assert (shell, flag) == ("/bin/sh", "-c")
    script = local(script).replace("/app/hapticsim", shlex.quote(hapticsim))
    subprocess.run([shell, flag, script], check=True, timeout=60)
    unsharded = os.path.join(tmp, "all.csv")
    plain = [local(a) for a in args if a != "--shard-from-env"]
    plain[plain.index("--out") + 1] = unsharded
    subprocess.run([hapticsim, *plain], check=True, timeout=300)
    merged = open(os.path.join(volume, "sweep.csv"), "rb").read()
    assert merged == open(unsharded, "rb").read(), "merged shards differ from the unsharded sweep"
    rows = merged.count(b"\n") - 1
print(f"k8s manifest: {n} shards of the Indexed Job merged = the unsharded sweep ({rows} rows); "
      f"image {service['image']}, {program}, uid {uid}")
