// ctest deploy_dockerfile_lint: node dockerfile_lint.mjs
//
// 1. docker/Dockerfile and docker/nginx.Dockerfile through dockerfile-utils' validator (the one
//    behind VS Code's Dockerfile support: instructions, flags, arguments, JSON forms, duplicate
//    CMD/ENTRYPOINT/HEALTHCHECK), every rule it has raised to an error, warnings counted as failures.
// 2. The practices the image relies on (hadolint-style, written here since hadolint is in neither
//    Debian nor npm): Debian 12 bases with a tag, apt-get update + install -y --no-install-recommends
//    + list cleanup in one RUN, exec-form ENTRYPOINT/CMD (the server must be PID 1 for SIGTERM), a
//    numeric non-root USER, a HEALTHCHECK on /healthz, EXPOSE = ARMPLAN_PORT, ARMPLAN_HOST 0.0.0.0,
//    the release preset built, its runtime component installed and copied whole, ldconfig after,
//    the server started from there, and the build's packages among scripts/setup's.
import { readFileSync } from "node:fs";
import { validate, ValidationSeverity } from "dockerfile-utils";
import { aptInstalled, Checks, fileAt, last, parseDockerfile, stageEnv } from "./lib.mjs";

const checks = new Checks("deploy_dockerfile_lint");
const E = ValidationSeverity.ERROR;
const strict = {
  deprecatedMaintainer: E, directiveCasing: E, emptyContinuationLine: E, instructionCasing: E,
  instructionCmdMultiple: E, instructionEntrypointMultiple: E, instructionHealthcheckMultiple: E,
  instructionJSONInSingleQuotes: E, instructionWorkdirRelative: E,
};

function commonRules(file) {
  const path = fileAt("docker", file);
  const content = readFileSync(path, "utf8");
  const diags = validate(content, strict);
  checks.ok(diags.length === 0, `${file}: dockerfile-utils finds nothing`,
    diags.map((d) => `line ${d.range.start.line + 1}: ${d.message}`).join("\n"));
  const { stages } = parseDockerfile(path);
  for (const s of stages) {
    checks.ok(/^debian:(12|bookworm)(-slim)?$/.test(s.from), `${file}:${s.instructions[0].line}: FROM ${s.from} is Debian 12 with a tag`);
  }
  for (const s of stages) {
    for (const ins of s.instructions.filter((i) => i.keyword === "RUN" && /apt-get\s+install/.test(i.text))) {
      const t = ins.text;
      const where = `${file}:${ins.line}`;
      checks.ok(/apt-get\s+update\b/.test(t), `${where}: apt-get update in the same RUN as apt-get install (no stale cached lists)`);
      checks.ok(/apt-get\s+install\s+(\S+\s+)*-y\b/.test(t) && /--no-install-recommends/.test(t), `${where}: apt-get install -y --no-install-recommends`);
      checks.ok(/rm -rf \/var\/lib\/apt\/lists/.test(t), `${where}: the apt lists are removed in the same RUN`);
      checks.ok(!/(^|\s)(apt|aptitude)\s+install/.test(t.replace(/apt-get/g, "")), `${where}: apt-get, not apt (whose CLI is not stable)`);
    }
    for (const ins of s.instructions.filter((i) => i.keyword === "ENTRYPOINT" || i.keyword === "CMD")) {
      checks.ok(ins.text.trim().startsWith("["), `${file}:${ins.line}: ${ins.keyword} in exec (JSON) form, so the program is PID 1 and gets the stop signal`);
    }
    checks.ok(!s.instructions.some((i) => i.keyword === "ADD"), `${file}: COPY, never ADD (no remote or auto-extracted sources)`);
  }
  return stages;
}

// --- docker/Dockerfile ---------------------------------------------------------------------------
const stages = commonRules("Dockerfile");
const final = stages[stages.length - 1];
const build = stages.find((s) => s.name === "build");
checks.ok(stages.length === 2 && build && final !== build, "Dockerfile: two stages, \"build\" and the runtime stage");

const user = last(final, "USER")?.args[0] ?? "";
checks.ok(/^[1-9][0-9]*(:[0-9]+)?$/.test(user), `runtime stage: USER ${user || "(none)"} is a numeric non-root uid (what runAsNonRoot can verify)`);
const env = stageEnv(final);
checks.ok(env.ARMPLAN_HOST === "0.0.0.0", `runtime stage: ARMPLAN_HOST=0.0.0.0 (${env.ARMPLAN_HOST})`);
const expose = last(final, "EXPOSE")?.args[0];
checks.ok(expose && expose.replace(/\/tcp$/, "") === env.ARMPLAN_PORT, `runtime stage: EXPOSE ${expose} = ARMPLAN_PORT ${env.ARMPLAN_PORT}`);
const hc = last(final, "HEALTHCHECK");
checks.ok(hc && /\/healthz\b/.test(hc.text) && /^CMD\b/.test(hc.text), "runtime stage: HEALTHCHECK CMD on /healthz");
const runtimePkgs = final.instructions.filter((i) => i.keyword === "RUN").flatMap((i) => aptInstalled(i.text));
checks.ok(!hc || !/\bcurl\b/.test(hc.text) || runtimePkgs.includes("curl"), "runtime stage: curl, which the HEALTHCHECK runs, is installed");
checks.ok(last(final, "STOPSIGNAL") === undefined || /^(SIGTERM|15)$/.test(last(final, "STOPSIGNAL").args[0]), "runtime stage: the stop signal is SIGTERM (the server drains on it)");

const entry = last(final, "ENTRYPOINT");
let entryArgv = [];
checks.guard("runtime stage: ENTRYPOINT is JSON", () => { entryArgv = JSON.parse(entry.text); });
const serverPath = entryArgv[0] || "";
checks.ok(/\/armplan-server$/.test(serverPath) && serverPath.startsWith("/"), `ENTRYPOINT runs armplan-server by absolute path (${serverPath})`);

// The build stage builds the release preset and installs its runtime component under a prefix; the
// runtime stage copies that prefix whole and starts the server from it. (deploy_image_runtime_libs
// runs the same install on this build and checks what it lays out.)
const buildRun = build.instructions.filter((i) => i.keyword === "RUN").map((i) => i.text).join(" && ");
checks.ok(/cmake\s+--preset\s+release\b/.test(buildRun) && /cmake\s+--build\s+--preset\s+release\b/.test(buildRun),
  "the build stage configures and builds the release preset");
const install = buildRun.match(/DESTDIR=(\/\S+)\s+cmake\s+--install\s+build\/release\s+--component\s+runtime\s+--prefix\s+(\/\S+)/);
const [staging, prefix] = [install?.[1]?.replace(/\/$/, ""), install?.[2]?.replace(/\/$/, "")];
checks.ok(install, `the build stage installs the runtime component for ${prefix} into ${staging} (DESTDIR)`);
const copyIndex = final.instructions.findIndex((i) => i.keyword === "COPY" && i.flags.from === "build");
const copy = final.instructions[copyIndex];
const norm = (p) => (p || "").replace(/\/+$/, "");
checks.ok(copy && copy.args.length === 2 && norm(copy.args[0]) === `${staging}${prefix}` && norm(copy.args[1]) === prefix,
  `the runtime stage copies the staged ${prefix} from the build stage to ${prefix}`, copy ? copy.args.join(" ") : "no COPY --from=build");
checks.ok(prefix && serverPath === `${prefix}/bin/armplan-server`, `the ENTRYPOINT is the installed ${prefix}/bin/armplan-server`);
checks.ok(final.instructions.slice(copyIndex + 1).some((i) => i.keyword === "RUN" && /\bldconfig\b/.test(i.text)),
  "ldconfig runs after the COPY (Ipopt dlopen()s libhsl.so by name: the library cache must know it)");
checks.ok(build.instructions.some((i) => i.keyword === "COPY" && i.args[0] === "."), "the build stage copies the context (filtered by .dockerignore)");

// The build packages are scripts/setup's (the list a developer's machine is made with).
const setup = readFileSync(fileAt("scripts", "setup"), "utf8");
// Its list, and what it adds to it where a machine lacks a tool (`packages+=(nodejs npm)`).
const setupList = [(setup.match(/^packages=\(([\s\S]*?)^\)/m) || [, ""])[1], ...[...setup.matchAll(/packages\+=\(([^)]*)\)/g)].map((m) => m[1])]
  .flatMap((list) => list.replace(/#.*$/gm, "").split(/\s+/)).filter(Boolean);
const buildPkgs = build.instructions.filter((i) => i.keyword === "RUN").flatMap((i) => aptInstalled(i.text));
checks.ok(setupList.length > 5, `scripts/setup's package list is read (${setupList.length} packages)`);
const notInSetup = buildPkgs.filter((p) => !setupList.includes(p));
checks.ok(buildPkgs.length > 0 && notInSetup.length === 0, `the build stage's ${buildPkgs.length} packages are all in scripts/setup`, `not in scripts/setup: ${notInSetup.join(" ")}`);
for (const p of ["coinor-libipopt-dev", "libcpp-httplib-dev", "libspdlog-dev", "nlohmann-json3-dev", "libeigen3-dev", "cmake"]) {
  checks.ok(buildPkgs.includes(p), `the build stage installs ${p}`);
}

// .dockerignore keeps the build tree and git out of the context.
const ignore = readFileSync(fileAt(".dockerignore"), "utf8").split("\n").map((l) => l.trim());
checks.ok(ignore.includes("build") || ignore.includes("build/") || ignore.includes("/build"), ".dockerignore leaves out build/");
checks.ok(ignore.includes(".git"), ".dockerignore leaves out .git");

// --- docker/nginx.Dockerfile ---------------------------------------------------------------------
const nginxStages = commonRules("nginx.Dockerfile");
const nginxPkgs = nginxStages.flatMap((s) => s.instructions.filter((i) => i.keyword === "RUN").flatMap((i) => aptInstalled(i.text)));
checks.ok(nginxPkgs.includes("nginx"), "nginx.Dockerfile installs Debian's nginx");
checks.ok(/daemon off/.test(last(nginxStages[nginxStages.length - 1], "ENTRYPOINT")?.text ?? last(nginxStages[nginxStages.length - 1], "CMD")?.text ?? ""), "nginx runs in the foreground (daemon off)");

checks.finish();
