// ctest deploy_k8s_schemas: node k8s_schemas.mjs ARMPLAN_SERVER_BINARY
//
// 1. Every document in deploy/k8s/*.yaml is validated against the Kubernetes API's JSON schema of
//    its apiVersion and kind, with the validators the npm package kubernetes-models generates from
//    the Kubernetes OpenAPI document (types, required fields, enums, int-or-string, quantities).
//    Kubernetes' schemas allow unknown fields (the API server drops them with a warning), so a
//    misspelt field would pass; like kubeconform's -strict, this check also refuses every field the
//    schema does not define: it records which properties the validator looks up in each object and
//    reports any that it never looked at, in objects it did not enumerate as a map.
// 2. What no schema can say: the objects refer to each other correctly, every ConfigMap key is a
//    variable the built server reads (its --help), workers per pod equal the CPU request, the
//    grace period covers the preStop sleep and the drain, the pod runs as the image's user.
import { readdirSync } from "node:fs";
import { createRequire } from "node:module";
import { Checks, fileAt, last, loadYaml, parseDockerfile, serverVariables } from "./lib.mjs";

const require = createRequire(import.meta.url);
const checks = new Checks("deploy_k8s_schemas");
const k8sDir = fileAt("deploy", "k8s");

// The model class of an apiVersion and kind, e.g. apps/v1 Deployment -> kubernetes-models/apps/v1.
function modelOf(apiVersion, kind) {
  let mod;
  try {
    mod = require(`kubernetes-models/${apiVersion}`);
  } catch {
    return undefined;
  }
  const cls = mod[kind];
  return cls && cls.apiVersion === apiVersion && cls.kind === kind ? cls : undefined;
}

// Validates data with cls's validator through proxies that record property look-ups; returns
// [schema errors, unknown fields].
function validateStrict(cls, data) {
  const records = [];
  const wrap = (value, path) => {
    if (value === null || typeof value !== "object") return value;
    const rec = { value, path, read: new Set(), enumerated: false, children: new Map() };
    if (!Array.isArray(value)) records.push(rec);
    return new Proxy(value, {
      get(target, key, receiver) {
        const v = Reflect.get(target, key, receiver);
        if (typeof key !== "string" || !Object.prototype.hasOwnProperty.call(target, key)) return v;
        rec.read.add(key);
        if (!rec.children.has(key)) rec.children.set(key, wrap(v, `${path}/${key}`));
        return rec.children.get(key);
      },
      ownKeys(target) {
        rec.enumerated = true;
        return Reflect.ownKeys(target);
      },
    });
  };
  let errors = [];
  try {
    cls.prototype.validate.call(wrap(data, ""));
  } catch (e) {
    errors = e.errors ? e.errors.map((x) => `${x.instancePath || "/"}: ${x.message || x.keyword} ${JSON.stringify(x.params)}`) : [String(e)];
  }
  const unknown = [];
  for (const r of records) {
    if (r.enumerated) continue; // a map (labels, data, limits): any key is its own
    for (const k of Object.keys(r.value)) if (!r.read.has(k)) unknown.push(`${r.path}/${k}`);
  }
  return [errors, unknown];
}

const objects = [];
const files = readdirSync(k8sDir).filter((f) => /\.ya?ml$/.test(f)).sort();
checks.ok(files.length > 0, `deploy/k8s has manifests (${files.join(", ")})`);
for (const f of files) {
  const docs = checks.guard(`deploy/k8s/${f} parses as YAML`, () => loadYaml(`${k8sDir}/${f}`));
  for (const [i, doc] of (docs || []).entries()) {
    const where = `deploy/k8s/${f}${docs.length > 1 ? `#${i}` : ""}`;
    const cls = modelOf(doc.apiVersion, doc.kind);
    if (!checks.ok(cls, `${where}: ${doc.apiVersion} ${doc.kind} is a known Kubernetes API type`)) continue;
    const [errors, unknown] = validateStrict(cls, doc);
    checks.ok(errors.length === 0, `${where}: ${doc.kind} ${doc.metadata?.name} matches the ${doc.apiVersion} ${doc.kind} schema`, errors.join("\n"));
    checks.ok(unknown.length === 0, `${where}: no field the schema does not define`, `unknown: ${unknown.join(", ")}`);
    objects.push({ ...doc, where });
  }
}

const one = (kind) => {
  const found = objects.filter((o) => o.kind === kind);
  checks.ok(found.length === 1, `exactly one ${kind}`, `found ${found.length}`);
  return found[0];
};
const deploy = one("Deployment");
const service = one("Service");
const config = one("ConfigMap");
const hpa = one("HorizontalPodAutoscaler");
const pdb = one("PodDisruptionBudget");

const matches = (selector, labels) =>
  selector && Object.keys(selector).length > 0 && Object.entries(selector).every(([k, v]) => labels?.[k] === v);
const cpuCores = (q) => (q === undefined ? NaN : /m$/.test(String(q)) ? parseFloat(q) / 1000 : parseFloat(q));

if (deploy && config) {
  const pod = deploy.spec.template;
  const labels = pod.metadata?.labels;
  const c = pod.spec.containers[0];
  const env = config.data || {};
  checks.ok(matches(deploy.spec.selector.matchLabels, labels), "the Deployment's selector matches its pod labels");
  checks.ok((c.envFrom || []).some((e) => e.configMapRef?.name === config.metadata.name), `the container takes its environment from ConfigMap ${config.metadata.name}`);

  const vars = checks.guard("the server's variables are read from its --help", () => serverVariables(process.argv[2]));
  if (vars) {
    const bad = Object.keys(env).filter((k) => !vars.has(k));
    checks.ok(bad.length === 0, `every ConfigMap key is a variable armplan-server reads (${Object.keys(env).length} keys)`, `not read by the server: ${bad.join(", ")}`);
    const envBad = (c.env || []).map((e) => e.name).filter((n) => n.startsWith("ARMPLAN_") && !vars.has(n));
    checks.ok(envBad.length === 0, "every ARMPLAN_ variable in the container's env is one the server reads", envBad.join(", "));
  }

  const workers = Number(env.ARMPLAN_WORKERS);
  const cpuRequest = cpuCores(c.resources?.requests?.cpu);
  checks.ok(Number.isInteger(workers) && workers >= 1, `ARMPLAN_WORKERS is set (${env.ARMPLAN_WORKERS}): the server's default would count the node's cores`);
  checks.ok(workers === cpuRequest, `workers per pod (${workers}) = the CPU request (${c.resources?.requests?.cpu})`);
  checks.ok(c.resources?.limits?.memory && c.resources?.requests?.memory, "memory request and limit are set");

  const port = Number(env.ARMPLAN_PORT || 8080);
  const named = Object.fromEntries((c.ports || []).map((p) => [p.name, p.containerPort]));
  const probePort = (p) => (typeof p === "number" ? p : named[p]);
  checks.ok((c.ports || []).some((p) => p.containerPort === port), `the container port is ARMPLAN_PORT (${port})`);
  checks.ok(c.livenessProbe?.httpGet?.path === "/healthz" && probePort(c.livenessProbe.httpGet.port) === port, "liveness probe: GET /healthz on the server's port");
  checks.ok(c.readinessProbe?.httpGet?.path === "/readyz" && probePort(c.readinessProbe.httpGet.port) === port, "readiness probe: GET /readyz on the server's port");

  const pre = c.lifecycle?.preStop;
  const sleepS = pre?.sleep ? pre.sleep.seconds : Number(pre?.exec?.command?.[0]?.endsWith("sleep") ? pre.exec.command[1] : NaN);
  const drainS = Number(env.ARMPLAN_DRAIN_TIMEOUT_MS ?? 30000) / 1000;
  const maxLimitS = Number(env.ARMPLAN_MAX_TIME_LIMIT_MS ?? 60000) / 1000;
  const grace = pod.spec.terminationGracePeriodSeconds ?? 30;
  checks.ok(sleepS > 0, `preStop sleeps (${sleepS} s) before the server gets SIGTERM`);
  checks.ok(grace > sleepS + drainS, `terminationGracePeriodSeconds ${grace} > preStop ${sleepS} s + drain timeout ${drainS} s`);
  checks.ok(drainS >= maxLimitS + 2, `the drain timeout (${drainS} s) lets an admitted plan finish: max time limit ${maxLimitS} s + the worker's 2 s`);

  const { stages } = parseDockerfile(fileAt("docker", "Dockerfile"));
  const imageUser = last(stages[stages.length - 1], "USER")?.args[0] || "";
  const [uid, gid] = imageUser.split(":").map(Number);
  const psc = pod.spec.securityContext || {};
  const csc = c.securityContext || {};
  checks.ok(psc.runAsNonRoot === true || csc.runAsNonRoot === true, "runAsNonRoot");
  checks.ok((csc.runAsUser ?? psc.runAsUser) === uid && (csc.runAsGroup ?? psc.runAsGroup ?? gid) === gid, `runs as the image's USER ${imageUser}`);
  checks.ok(csc.readOnlyRootFilesystem === true && csc.allowPrivilegeEscalation === false, "read-only root filesystem, no privilege escalation");
}

if (deploy && service) {
  const labels = deploy.spec.template.metadata?.labels;
  const cports = deploy.spec.template.spec.containers.flatMap((c) => c.ports || []);
  checks.ok(matches(service.spec.selector, labels), "the Service selects the Deployment's pods");
  const bad = service.spec.ports.filter((p) => !cports.some((c) => c.name === p.targetPort || c.containerPort === p.targetPort));
  checks.ok(bad.length === 0, "every Service targetPort is a container port", JSON.stringify(bad));
}
if (deploy && hpa) {
  const ref = hpa.spec.scaleTargetRef;
  checks.ok(ref.kind === "Deployment" && ref.name === deploy.metadata.name && ref.apiVersion === deploy.apiVersion, "the HPA scales the Deployment");
  checks.ok((hpa.spec.metrics || []).some((m) => m.type === "Resource" && m.resource?.name === "cpu"), "the HPA scales on CPU");
  checks.ok((hpa.spec.minReplicas ?? 1) >= 2, `the HPA keeps at least 2 pods (${hpa.spec.minReplicas}), so one can drain while another serves`);
}
if (deploy && pdb) {
  checks.ok(matches(pdb.spec.selector?.matchLabels, deploy.spec.template.metadata?.labels), "the PodDisruptionBudget selects the Deployment's pods");
}
checks.finish();
