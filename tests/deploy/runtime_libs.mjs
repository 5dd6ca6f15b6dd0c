// ctest deploy_image_runtime_libs: node runtime_libs.mjs BINARY_DIR
//
// docker/Dockerfile's build stage runs `DESTDIR=S cmake --install build/release --component runtime
// --prefix P`, its runtime stage copies S/P to P, runs ldconfig and installs Debian packages by
// name. This runs the same install from this build tree into a temporary DESTDIR and checks, on
// what it lays out:
//   - the ENTRYPOINT is there, with armplan-worker beside it;
//   - every library an installed ELF links (readelf -d, NEEDED) is owned (dpkg -S, on this Debian
//     12 machine) by a package the runtime stage installs, or by one every Debian root has;
//   - libhsl.so, which Ipopt dlopen()s by name, is installed where the worker will find it in the
//     image: in a directory of Debian's library path (with ldconfig after the COPY), or where an
//     $ORIGIN-relative RPATH of the worker points (else every plan would fall back to MUMPS);
//   - no RPATH has an empty entry (which would search the working directory);
//   - the planning executables (armplan-worker, the armplan CLI) link tcmalloc and export their own
//     Ipopt::CpuTime / Ipopt::SysTime.
// A new library dependency, or an install rule that moves a file, fails here in CI rather than in a
// container. (docker/check-image goes further: the real image, built with buildah, ldd inside it.)
import { execFileSync } from "node:child_process";
import { existsSync, mkdtempSync, readdirSync, readFileSync, realpathSync, rmSync, statSync } from "node:fs";
import { tmpdir } from "node:os";
import { dirname, join, relative, resolve } from "node:path";
import { aptInstalled, Checks, fileAt, last, parseDockerfile } from "./lib.mjs";

const checks = new Checks("deploy_image_runtime_libs");
// In every Debian root (essential packages and what they depend on: libc6 and libgcc-s1 come with
// any essential binary).
const base = new Set(["libc6", "libgcc-s1"]);
const binaryDir = process.argv[2];

const { stages } = parseDockerfile(fileAt("docker", "Dockerfile"));
const final = stages[stages.length - 1];
const build = stages.find((s) => s.name === "build");
const installed = new Set(final.instructions.filter((i) => i.keyword === "RUN").flatMap((i) => aptInstalled(i.text)));
checks.ok(installed.size > 0, `the runtime stage installs ${[...installed].join(" ")}`);
const buildRun = build.instructions.filter((i) => i.keyword === "RUN").map((i) => i.text).join(" && ");
const m = buildRun.match(/DESTDIR=\S+\s+cmake\s+--install\s+build\/release\s+--component\s+(\S+)\s+--prefix\s+(\/\S+)/);
const [component, imagePrefix] = [m?.[1], m?.[2]?.replace(/\/$/, "")];
checks.ok(m, `the build stage installs component ${component} for ${imagePrefix}`);
const copyIndex = final.instructions.findIndex((i) => i.keyword === "COPY" && i.flags.from === "build");
const ldconfigAfterCopy = final.instructions.slice(copyIndex + 1).some((i) => i.keyword === "RUN" && /\bldconfig\b/.test(i.text));
// Debian's library path (the same files a debian:12 root has): /etc/ld.so.conf and its includes.
const ldPath = new Set(["/lib", "/usr/lib", "/lib/x86_64-linux-gnu", "/usr/lib/x86_64-linux-gnu"]);
for (const f of ["/etc/ld.so.conf", ...(existsSync("/etc/ld.so.conf.d") ? readdirSync("/etc/ld.so.conf.d").filter((n) => n.endsWith(".conf")).map((n) => `/etc/ld.so.conf.d/${n}`) : [])]) {
  if (!existsSync(f)) continue;
  for (const line of readFileSync(f, "utf8").split("\n")) if (/^\//.test(line.trim())) ldPath.add(line.trim());
}
const entry = JSON.parse(last(final, "ENTRYPOINT")?.text || "[]")[0] || "";

const run = (cmd, args) => execFileSync(cmd, args, { encoding: "utf8", stdio: ["ignore", "pipe", "pipe"] });

// The package owning a library path: dpkg knows each file by the path its package ships, which with
// Debian 12's merged /usr may be /lib/... or /usr/lib/..., of the symlink or of its target.
function owner(path) {
  const candidates = new Set();
  for (const p of [path, existsSync(path) ? realpathSync(path) : path]) {
    candidates.add(p);
    candidates.add(p.replace(/^\/usr\/lib\//, "/lib/"));
    candidates.add(p.replace(/^\/lib\//, "/usr/lib/"));
  }
  for (const c of candidates) {
    try {
      return run("dpkg", ["-S", c]).split(":")[0].trim();
    } catch {
      /* not this spelling */
    }
  }
  return undefined;
}

const walk = (d) => readdirSync(d).flatMap((n) => {
  const p = join(d, n);
  return statSync(p).isDirectory() ? walk(p) : [p];
});
const isElf = (p) => readFileSync(p).subarray(0, 4).equals(Buffer.from([0x7f, 0x45, 0x4c, 0x46]));

const destdir = mkdtempSync(join(tmpdir(), "armplan-image-"));
const prefix = join(destdir, imagePrefix || "/usr/local");
const inImage = (p) => "/" + relative(destdir, p);   // where an installed file is in the image
try {
  const ok = checks.guard(`DESTDIR=<tmp> cmake --install ${binaryDir} --component ${component} --prefix ${imagePrefix}`, () => {
    execFileSync("cmake", ["--install", binaryDir, "--component", component, "--prefix", imagePrefix],
      { encoding: "utf8", stdio: ["ignore", "pipe", "pipe"], env: { ...process.env, DESTDIR: destdir } });
    return true;
  });
  if (ok && m) {
    const files = existsSync(prefix) ? walk(prefix) : [];
    checks.ok(files.length > 0, `the install lays out ${files.map(inImage).join(", ")}`);
    const server = join(destdir, entry);
    checks.ok(entry && existsSync(server), `the ENTRYPOINT ${entry} is installed`);
    checks.ok(entry && existsSync(join(dirname(server), "armplan-worker")), "armplan-worker is installed beside armplan-server");
    const hsl = files.find((f) => f.endsWith("/libhsl.so"));
    const hslDir = hsl ? dirname(inImage(hsl)) : undefined;
    checks.ok(hsl, `libhsl.so is installed (${hsl ? inImage(hsl) : "missing"})`);
    const onLdPath = hslDir && ldPath.has(hslDir) && ldconfigAfterCopy;
    if (hsl) console.log(`info  ${hslDir} is ${ldPath.has(hslDir) ? "" : "not "}on Debian's library path; ldconfig after the COPY: ${ldconfigAfterCopy}`);
    for (const f of files.filter(isElf)) {
      const name = relative(prefix, f);
      const dyn = run("readelf", ["-d", f]);
      const needed = [...dyn.matchAll(/\(NEEDED\)\s+Shared library: \[([^\]]+)\]/g)].map((x) => x[1]);
      const ldd = run("ldd", [f]);
      for (const lib of needed) {
        const quoted = lib.replace(/[.+]/g, "\\$&");
        // ldd names the dynamic loader (NEEDED by a library with dynamic TLS) by its path alone.
        const path = ldd.match(new RegExp(`^\\s*${quoted} => (\\S+)`, "m"))?.[1] ??
          ldd.match(new RegExp(`^\\s*(/\\S*/${quoted}) \\(`, "m"))?.[1];
        const pkg = path ? owner(path) : undefined;
        const bare = pkg?.replace(/:.*$/, "");
        checks.ok(bare && (installed.has(bare) || base.has(bare)),
          `${name}: ${lib} (${path ?? "not found"}) is owned by ${pkg ?? "?"}, which the runtime stage installs (or every Debian root has)`,
          bare ? `add ${bare} to the runtime stage's apt-get install in docker/Dockerfile` : "");
      }
      const rpath = dyn.match(/\((RPATH|RUNPATH)\)\s+Library r(?:un)?path: \[([^\]]*)\]/);
      const dirs = rpath ? rpath[2].split(":") : [];
      if (rpath) {
        console.log(`info  ${name}: ${rpath[1]} ${rpath[2]}`);
        checks.ok(!dirs.includes(""), `${name}: no empty ${rpath[1]} entry (it would search the working directory)`, rpath[2]);
      }
      if (/bin\/armplan(-worker)?$/.test(name)) {
        // The planning executables' malloc (top-level CMakeLists.txt: a fifth of a warm MPC step).
        checks.ok(needed.includes("libtcmalloc_minimal.so.4"), `${name}: links tcmalloc`, needed.join(" "));
        // Ipopt's getrusage clocks replaced (solver/src/ipopt_clocks.cpp): only an exported
        // definition interposes on libipopt's calls.
        const dynsyms = run("readelf", ["--dyn-syms", "-W", f]);
        for (const sym of ["_ZN5Ipopt7CpuTimeEv", "_ZN5Ipopt7SysTimeEv"])
          checks.ok(new RegExp(`\\sFUNC\\s+GLOBAL\\s+DEFAULT\\s+\\d+\\s+${sym}$`, "m").test(dynsyms),
            `${name}: defines and exports ${sym}`);
      }
      if (/armplan-worker$/.test(name)) {
        const viaRpath = rpath?.[1] === "RPATH" && dirs.some((d) => d.startsWith("$ORIGIN") &&
          resolve(dirname(inImage(f)), d.replace("$ORIGIN", ".")) === hslDir);
        checks.ok(hsl && (onLdPath || viaRpath),
          `${name}: finds libhsl.so in the image (${onLdPath ? "library path + ldconfig" : viaRpath ? "$ORIGIN RPATH" : "no way"})`);
      }
    }
  }
} finally {
  rmSync(destdir, { recursive: true, force: true });
}
checks.finish();
