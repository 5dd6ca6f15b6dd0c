// Shared by the deploy checks (tests/deploy/CMakeLists.txt): a check list that prints what it
// found and exits non-zero on any failure, YAML loading, the server's real variable names, and the
// Dockerfile's stages.
import { execFileSync } from "node:child_process";
import { existsSync, readFileSync } from "node:fs";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { parseAllDocuments } from "yaml";
import { DockerfileParser } from "dockerfile-ast";

export const repo = resolve(dirname(fileURLToPath(import.meta.url)), "..", "..");

export class Checks {
  constructor(name) {
    this.name = name;
    this.passed = 0;
    this.failed = 0;
  }
  ok(cond, what, detail = "") {
    if (cond) {
      this.passed++;
      console.log(`ok    ${what}`);
    } else {
      this.failed++;
      console.log(`FAIL  ${what}${detail ? `\n      ${String(detail).replace(/\n/g, "\n      ")}` : ""}`);
    }
    return cond;
  }
  // Runs fn; an exception is a failure of `what` (so that one broken file does not hide the rest).
  guard(what, fn) {
    try {
      return fn();
    } catch (e) {
      this.ok(false, what, e.stack || e);
      return undefined;
    }
  }
  finish() {
    console.log(`${this.name}: ${this.passed} passed, ${this.failed} failed`);
    process.exit(this.failed ? 1 : 0);
  }
}

// Every document of a YAML file, as plain data; YAML errors (duplicate keys among them) throw.
export function loadYaml(path) {
  const docs = parseAllDocuments(readFileSync(path, "utf8"), { uniqueKeys: true });
  return docs
    .map((d) => {
      if (d.errors.length) throw new Error(`${path}: ${d.errors.map((e) => e.message).join("; ")}`);
      return d.toJS();
    })
    .filter((d) => d !== null && d !== undefined);
}

// The variables armplan-server really reads, from its --help ("(Env:ARMPLAN_X)", CLI11's).
export function serverVariables(serverBinary) {
  if (!serverBinary || !existsSync(serverBinary)) throw new Error(`no server binary at ${serverBinary}`);
  const help = execFileSync(serverBinary, ["--help"], { encoding: "utf8" });
  const vars = new Set([...help.matchAll(/\(Env:(ARMPLAN_[A-Z0-9_]+)\)/g)].map((m) => m[1]));
  if (vars.size < 5) throw new Error(`too few variables in ${serverBinary} --help:\n${help}`);
  return vars;
}

// A Dockerfile's stages: [{from, name, instructions: [{keyword, args, flags, props, text, line}]}]:
// args are the instruction's arguments as written (text: joined into one line), flags its --name=value
// options, props the name=value pairs of ENV, ARG and LABEL.
export function parseDockerfile(path) {
  const content = readFileSync(path, "utf8");
  const df = DockerfileParser.parse(content);
  const stages = [];
  for (const ins of df.getInstructions()) {
    const keyword = ins.getKeyword();
    const args = ins.getArguments().map((a) => a.getValue());
    const flags = Object.fromEntries((ins.getFlags ? ins.getFlags() : []).map((f) => [f.getName(), f.getValue()]));
    const props = Object.fromEntries((ins.getProperties ? ins.getProperties() : []).map((p) => [p.getName(), p.getValue() ?? ""]));
    const item = { keyword, args, flags, props, text: args.join(" "), line: ins.getRange().start.line + 1 };
    if (keyword === "FROM") {
      const asIndex = args.findIndex((a) => a.toUpperCase() === "AS");
      stages.push({ from: args[0], name: asIndex >= 0 ? args[asIndex + 1] : undefined, instructions: [item] });
    } else if (stages.length) {
      stages[stages.length - 1].instructions.push(item);
    }
  }
  return { content, stages };
}

// The packages an `apt-get install` in a RUN names (words after "install" that are not options,
// up to the next shell operator).
export function aptInstalled(runText) {
  const out = [];
  for (const m of runText.matchAll(/apt-get\s+install\s+([^&|;]*)/g)) {
    for (const w of m[1].trim().split(/\s+/)) if (w && !w.startsWith("-")) out.push(w);
  }
  return out;
}

// The environment a stage ends with (ENV k=v ...), with what earlier ENVs set.
export function stageEnv(stage) {
  return Object.assign({}, ...stage.instructions.filter((i) => i.keyword === "ENV").map((i) => i.props));
}

export function last(stage, keyword) {
  return stage.instructions.filter((i) => i.keyword === keyword).pop();
}

export const fileAt = (...p) => join(repo, ...p);
