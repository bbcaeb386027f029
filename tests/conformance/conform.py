#!/usr/bin/python3
"""The conformance run's bookkeeping: which piglit tests run, and what came of them.

  conform.py list [--suites A,B] [--quick] [--slice] --out TESTS.txt
      the test names to pass to `piglit run --test-list`, sorted, one per line
  conform.py suites
      the suite names --suites accepts
  conform.py progress RESULTS_DIR TOTAL
      one line: how many tests of a run in progress are done, and how many passed
  conform.py lost RESULTS_DIR
      the tests of a run that found no server (to run them again)
  conform.py report --tests TESTS.txt --direct DIR --one DIR --wall DIR --out DIR
                    [--expectations DIR] [--results-dir DIR] [--command TEXT] [--partial]
      OUT/table.md (also printed): per suite the tests, and how many pass directly, through
      one server and through the wall; the regressions by name, compared with the
      expectations. Exit status 1 for a regression not expected, an expected one that
      passes, or a run that did not run. --partial: only the tests every run has finished
      (for runs still going).
  conform.py make-slice --direct DIR [--direct DIR...] --out SLICE.txt
      the CI slice by its rule, from direct runs of the rule's tests
  conform.py slice-check --tests SLICE.txt --direct DIR --through DIR --mode NAME
      the CI slice: every test that passes directly passes through, except those the slice
      file marks as known bugs (`NAME  #known one,wall: reason`); exit status 1 otherwise.

Only Debian's python3 standard library; piglit's profiles are read as the XML files the
Debian package ships (tests/*.xml.gz), its results as the JSON its json backend writes.
"""

import argparse
import bz2
import collections
import gzip
import json
import os
import re
import sys
import xml.etree.ElementTree as ET

PIGLIT = '/usr/lib/x86_64-linux-gnu/piglit'
# The `quick` meta profile's parts: C tests, shader_runner tests, glslparsertest tests.
PROFILES = ['quick_gl', 'quick_shader', 'glslparser']

SUITES = collections.OrderedDict()
for v in ['1.0', '1.1', '1.2', '1.3', '1.4', '1.5', '2.0', '2.1', '3.0', '3.1', '3.2', '3.3']:
    SUITES['gl-' + v] = 'spec@!opengl ' + v + '@'
for v in ['1.10', '1.20', '1.30', '1.40', '1.50']:
    SUITES['glsl-' + v] = 'spec@glsl-' + v + '@'
for e in ['arb_vertex_array_object', 'arb_sync', 'arb_framebuffer_object',
          'ext_framebuffer_object', 'arb_map_buffer_range', 'arb_uniform_buffer_object',
          'arb_draw_instanced', 'arb_draw_elements_base_vertex', 'arb_texture_storage',
          'arb_sampler_objects', 'arb_timer_query', 'khr_debug', 'arb_debug_output']:
    SUITES[e] = 'spec@' + e + '@'
# piglit's GLX tests (the window-system issue): contexts, drawables, pbuffers, pixmaps, the
# GLX extensions.
SUITES['glx'] = 'glx@'
# piglit's EGL tests (EGL 1.4 and the KHR/EXT/MESA extensions), through the faker's EGL on
# GLX. Only asked for by name: piglit runs them on its x11_egl platform, not glx
# (`run.sh --suites egl --platform x11_egl`).
SUITES['egl'] = 'spec@egl'
OPT_IN_SUITES = ['egl']

# The sample (tests/conformance/README.md): a directory (the name's first three parts,
# e.g. spec@glsl-1.10@execution) with more than SAMPLE_ABOVE tests runs every SAMPLE_EVERY-th
# of them by sorted name, starting with the first. Fixed by the names alone, never by results.
SAMPLE_ABOVE = 300
SAMPLE_EVERY = 16
# --quick: every QUICK_EVERY-th test of each suite after that (for trying the machinery).
QUICK_EVERY = 25
# The CI slice (integration.conformance_slice): every SLICE_EVERY-th test of the full list.
SLICE_EVERY = 11

PASS = 'pass'


def all_tests():
    names = []
    for p in PROFILES:
        root = ET.parse(gzip.open(os.path.join(PIGLIT, 'tests', p + '.xml.gz'))).getroot()
        names.extend(t.get('name') for t in root.iter('Test'))
    return names


def suite_of(name):
    for s, prefix in SUITES.items():
        if name.startswith(prefix):
            return s
    return None


def directory_of(name):
    return '@'.join(name.split('@')[:3])


def select(suites, quick=False, sample=True):
    """The run's tests: name -> suite, in sorted order."""
    by_suite = collections.defaultdict(list)
    for n in sorted(set(all_tests())):
        s = suite_of(n)
        if s in suites:
            by_suite[s].append(n)
    chosen = []
    for s in suites:
        names = by_suite[s]
        if sample:
            dirs = collections.Counter(directory_of(n) for n in names)
            index = collections.Counter()
            kept = []
            for n in names:
                d = directory_of(n)
                i = index[d]
                index[d] += 1
                if dirs[d] <= SAMPLE_ABOVE or i % SAMPLE_EVERY == 0:
                    kept.append(n)
            names = kept
        if quick:
            names = names[::QUICK_EVERY]
        chosen.extend(names)
    return chosen


def parse_suites(text):
    if not text:
        return [s for s in SUITES if s not in OPT_IN_SUITES]
    out = []
    for s in text.split(','):
        s = s.strip()
        if s not in SUITES:
            sys.exit('conform.py: unknown suite %r (the suites: %s)' % (s, ', '.join(SUITES)))
        out.append(s)
    return out


def read_results(path):
    """Test name -> result dict, from a finished run (results.json[.bz2|.gz]) or one in
    progress (tests/N.json, one per test); the results of PATH-rerun (the tests that found
    no server, run again) replace PATH's."""
    tests = read_run(path)
    if os.path.isdir(path + '-rerun'):
        tests.update(read_run(path + '-rerun'))
    return tests


def read_run(path):
    for f in ['results.json', 'results.json.bz2', 'results.json.gz']:
        p = os.path.join(path, f)
        if os.path.exists(p):
            op = bz2.open if f.endswith('bz2') else gzip.open if f.endswith('gz') else open
            with op(p, 'rt') as fh:
                return json.load(fh)['tests']
    tests = {}
    d = os.path.join(path, 'tests')
    if os.path.isdir(d):
        for f in os.listdir(d):
            try:
                with open(os.path.join(d, f)) as fh:
                    tests.update(json.load(fh))
            except (ValueError, OSError):
                pass  # being written
    return tests


def read_list(path):
    """Test names of a list file; `#` starts a comment."""
    names = []
    with open(path) as fh:
        for line in fh:
            n = line.split('#')[0].strip()
            if n:
                names.append(n)
    return names


def read_expectations(path):
    """test name -> reason, from `test-name  # reason` lines."""
    out = collections.OrderedDict()
    if not os.path.exists(path):
        return out
    with open(path) as fh:
        for line in fh:
            if not line.strip() or line.lstrip().startswith('#'):
                continue
            name, _, reason = line.partition('#')
            out[name.strip()] = reason.strip()
    return out


ERROR_WORDS = re.compile(r'fail|error|expected|observed|probe|mismatch|assert|abort|'
                         r'segmentation|timed out|tessera:|unexpected|wrong|invalid|crash',
                         re.IGNORECASE)


LOST = re.compile(r'end of stream|connection reset|broken pipe',
                  re.IGNORECASE)


def first_errors(result, count=6):
    """The first lines of a test's output that say what went wrong."""
    lines = []
    for stream in ('err', 'out'):
        for line in (result.get(stream) or '').splitlines():
            line = line.rstrip()
            if line and (stream == 'err' or ERROR_WORDS.search(line)) and \
                    not line.startswith('PIGLIT: {"subtest"'):
                lines.append(line[:300])
    if not lines:
        lines = [l.rstrip()[:300] for l in (result.get('out') or '').splitlines()
                 if l.strip()][-count:]
    if result.get('result') == 'timeout':
        lines.insert(0, '(timed out)')
    # Tessera's own messages say most about what broke: first.
    lines.sort(key=lambda l: 'tessera:' not in l)
    seen, out = set(), []
    for l in lines:
        if l not in seen:
            seen.add(l)
            out.append(l)
    return out[:count]


def status(results, name):
    r = results.get(name)
    return r['result'] if r else 'notrun'


MODES = [('one', 'one-server', 'one server'), ('wall', 'wall', 'wall')]


def write_early_results(results_dir, mode_file, mode_title, regressions, direct, through, env,
                        deaths):
    os.makedirs(results_dir, exist_ok=True)
    path = os.path.join(results_dir, mode_file + '.md')
    with open(path + '.tmp', 'w') as fh:
        fh.write('# Pass directly, not through %s (%d tests)\n\n' % (mode_title, len(regressions)))
        fh.write('Each test ran as piglit ran it, with this environment in front:\n`%s`\n\n' % env)
        if deaths:
            fh.write('Servers that died during the run (the test that held the slot):\n\n'
                     '```\n%s\n```\n\n' % deaths.rstrip())
        for n in regressions:
            r = through[n]
            fh.write('## %s\n\n' % n)
            fh.write('- result: %s (directly: %s)\n' % (r['result'], direct[n]['result']))
            fh.write('- command: `%s`\n' % r.get('command', '?'))
            fh.write('- environment: `%s`\n' % r.get('environment', ''))
            fh.write('- first error lines:\n\n```\n%s\n```\n\n' % '\n'.join(first_errors(r)))
    os.replace(path + '.tmp', path)


def cmd_report(a):
    tests = read_list(a.tests)
    direct = read_results(a.direct)
    runs = {'one': read_results(a.one) if a.one else {},
            'wall': read_results(a.wall) if a.wall else {}}
    run_modes = [m for m in MODES if getattr(a, m[0])]
    if a.partial:
        # Runs still going: only the tests every run has finished.
        done = lambda r, n: status(r, n) not in ('notrun', 'incomplete')
        tests = [n for n in tests if done(direct, n) and all(done(runs[m[0]], n)
                                                             for m in run_modes)]
    by_suite = collections.OrderedDict((s, []) for s in SUITES)
    for n in tests:
        by_suite.setdefault(suite_of(n) or 'other', []).append(n)
    problems = []
    lines = []
    head = '| suite | tests | direct |' + ''.join(' %s |' % m[2] for m in run_modes) + \
        ' regressions |'
    lines += [head, '|' + '---|' * (head.count('|') - 1)]
    total = collections.Counter()
    regress = {m[0]: [] for m in run_modes}
    no_server = {m[0]: [] for m in run_modes}
    for s, names in by_suite.items():
        if not names:
            continue
        row = collections.Counter()
        row['tests'] = len(names)
        for n in names:
            d = status(direct, n) == PASS
            row['direct'] += d
            for m in run_modes:
                t = status(runs[m[0]], n) == PASS
                row[m[0]] += t
                if d and not t:
                    if met_no_server(runs[m[0]].get(n)):
                        no_server[m[0]].append(n)
                    else:
                        regress[m[0]].append(n)
        total.update(row)
        lines.append('| %s | %d | %d |' % (s, row['tests'], row['direct']) +
                     ''.join(' %d |' % row[m[0]] for m in run_modes) +
                     ' %s |' % ', '.join('%d %s' % (sum(1 for n in regress[m[0]] if n in names),
                                                    m[2]) for m in run_modes))
    lines.append('| **all** | %d | %d |' % (total['tests'], total['direct']) +
                 ''.join(' %d |' % total[m[0]] for m in run_modes) +
                 ' %s |' % ', '.join('%d %s' % (len(regress[m[0]]), m[2]) for m in run_modes))
    notrun = [n for n in tests if n not in direct]
    if notrun:
        problems.append('%d tests did not run directly (first: %s)' % (len(notrun), notrun[0]))
    if tests and total['direct'] == 0:
        problems.append('no test passed directly: the run itself is broken')
    for m in run_modes:
        if no_server[m[0]]:
            problems.append('%d tests found no server through %s even when run again, so say '
                            'nothing (first: %s)' % (len(no_server[m[0]]), m[2],
                                                     no_server[m[0]][0]))
        missing = [n for n in tests if n not in runs[m[0]]]
        if missing:
            problems.append('%d tests did not run through %s (first: %s)' %
                            (len(missing), m[2], missing[0]))
    lines.append('')
    # Where the time goes (the tests' own seconds, summed; runs overlap --jobs + 1 tests).
    secs = lambda r, names: sum(max(0.0, (r.get(n) or {}).get('time', {}).get('end', 0) -
                                    (r.get(n) or {}).get('time', {}).get('start', 0))
                                for n in names)
    lines += ['| suite | test seconds direct |' + ''.join(' %s |' % m[2] for m in run_modes),
              '|---|---|' + '---|' * len(run_modes)]
    for s, names in by_suite.items():
        if names:
            lines.append('| %s | %.0f |' % (s, secs(direct, names)) +
                         ''.join(' %.0f |' % secs(runs[m[0]], names) for m in run_modes))
    lines.append('')
    envs = dict(a.env or [])
    for key, file_, title in run_modes:
        exp = read_expectations(os.path.join(a.expectations, file_ + '.txt')) \
            if a.expectations else {}
        run_set = set(tests)
        new = [n for n in regress[key] if n not in exp]
        expected = [n for n in regress[key] if n in exp]
        fixed = [n for n in exp if n in run_set and status(direct, n) == PASS and
                 status(runs[key], n) == PASS]
        lines.append('## Through %s: %d regressions' % (title, len(regress[key])))
        lines.append('')
        for n in regress[key]:
            why = exp.get(n) or 'NEW: ' + '; '.join(first_errors(runs[key].get(n, {}), 1))
            lines.append('- `%s` (%s): %s' % (n, status(runs[key], n), why))
        lines.append('')
        if a.expectations:
            lines.append('Against expectations/%s.txt: %d expected, %d new, %d expected but '
                         'passing.' % (file_, len(expected), len(new), len(fixed)))
            for n in new:
                problems.append('new failure through %s: %s' % (title, n))
            for n in fixed:
                problems.append('unexpected pass through %s (remove it from expectations/%s.txt):'
                                ' %s' % (title, file_, n))
            lines.append('')
        deaths = os.path.join(a.out, key + '-server-deaths.txt')
        deaths = open(deaths).read() if os.path.exists(deaths) else ''
        if deaths:
            # The test holding the slot has mostly ended by the time the death is seen;
            # the tests that lost their server say so themselves.
            lost = [n for n in tests if LOST.search((runs[key].get(n) or {}).get('out', '') or '')
                    or LOST.search((runs[key].get(n) or {}).get('err', '') or '')]
            deaths += '\ntests that lost their server: %s\n' % (', '.join(lost) or 'none')
            lines += ['Servers that died through %s (each started again):' % title, '',
                      '```', deaths.rstrip(), '```', '']
            problems.append('crservers died through %s (%s-server-deaths.txt)' % (title, key))
        if a.results_dir:
            write_early_results(a.results_dir, file_, title, regress[key], direct, runs[key],
                                envs.get(key, ''), deaths)
    if a.command:
        lines.append('Command: `%s`' % a.command)
        lines.append('')
    if problems:
        lines.append('## Problems')
        lines.append('')
        lines.extend('- ' + p for p in problems)
        lines.append('')
    text = '\n'.join(lines)
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, 'table.md'), 'w') as fh:
        fh.write(text + '\n')
    print(text)
    return 1 if problems else 0


def cmd_slice_check(a):
    """Every test of the slice that passes directly passes through, or is a known bug."""
    known = {}
    with open(a.tests) as fh:
        for line in fh:
            m = re.match(r'\s*([^#]+?)\s*#known (\S+): (.*)$', line)
            if m and a.mode in m.group(2).split(','):
                known[m.group(1)] = m.group(3)
    tests = read_list(a.tests)
    direct, through = read_results(a.direct), read_results(a.through)
    bad, fixed, passed = [], [], 0
    for n in tests:
        d, t = status(direct, n), status(through, n)
        if d != PASS:
            continue
        passed += 1
        if t != PASS and n not in known:
            bad.append('%s: %s through %s (%s)' % (n, t, a.mode,
                                                   ' | '.join(first_errors(through.get(n, {}),
                                                                           3))))
        if t == PASS and n in known:
            fixed.append(n)
    print('%d of %d slice tests pass directly; through %s: %d pass, %d known bugs' %
          (passed, len(tests), a.mode,
           sum(1 for n in tests if status(through, n) == PASS), len(known)))
    for n, why in known.items():
        print('known bug through %s: %s: %s (%s)' % (a.mode, n, why, status(through, n)))
    if passed < len(tests) // 2:
        bad.append('only %d of %d slice tests pass directly' % (passed, len(tests)))
    for b in bad:
        print('FAIL: ' + b)
    for n in fixed:
        print('FAIL: %s is marked #known %s but passes: remove the mark' % (n, a.mode))
    return 1 if bad or fixed else 0


# A test that met no server (its slot's server had died and was not back yet).
NO_SERVER = re.compile(r"cannot reach the server|handshake with .* failed")


def met_no_server(r):
    return bool(r) and r.get('result') != PASS and bool(
        NO_SERVER.search(r.get('out') or '') or NO_SERVER.search(r.get('err') or ''))


def cmd_lost(a):
    for n, r in sorted(read_run(a.results).items()):
        if met_no_server(r):
            print(n)
    return 0


def cmd_make_slice(a):
    """slice.txt from the rule and a direct run of the rule's tests on this machine; marks
    of known bugs in an existing slice file are kept."""
    names = select(parse_suites(''))[::SLICE_EVERY]
    direct = {}
    for d in a.direct:
        direct.update(read_results(d))
    marks = {}
    if os.path.exists(a.out):
        with open(a.out) as fh:
            for line in fh:
                m = re.match(r'\s*([^#]+?)\s*(#known .*)$', line)
                if m:
                    marks[m.group(1)] = m.group(2)
    lines = ['# The CI slice (integration.conformance_slice, tests/conformance/README.md):',
             '# every %d-th test of the conformance run\'s full list (`conform.py list`), by' %
             SLICE_EVERY,
             '# suite and sorted name, less those that do not pass directly on Debian 12',
             '# (Mesa 22.3.6 llvmpipe), which stay here as comments. Made by',
             '# `conform.py make-slice --direct DIR --out slice.txt`. A test that fails through',
             '# Tessera stays, marked `#known one,wall: reason` until it is fixed.']
    for n in names:
        st = status(direct, n)
        if st == PASS:
            lines.append(n + ('  ' + marks[n] if n in marks else ''))
        else:
            lines.append('# not passing directly (%s): %s' % (st, n))
    with open(a.out, 'w') as fh:
        fh.write('\n'.join(lines) + '\n')
    print('%d tests, %d pass directly' % (len(names), sum(status(direct, n) == PASS
                                                          for n in names)))
    return 0


def cmd_progress(a):
    d = os.path.join(a.results, 'tests')
    done = passed = 0
    if os.path.isdir(d):
        for f in os.listdir(d):
            try:
                with open(os.path.join(d, f)) as fh:
                    for r in json.load(fh).values():
                        done += 1
                        passed += r.get('result') == PASS
            except (ValueError, OSError):
                pass
    print('%d/%s done, %d pass' % (done, a.total, passed))
    return 0


def main():
    p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    sub = p.add_subparsers(dest='cmd', required=True)
    s = sub.add_parser('list')
    s.add_argument('--suites', default='')
    s.add_argument('--quick', action='store_true')
    s.add_argument('--slice', action='store_true')
    s.add_argument('--out', required=True)
    sub.add_parser('suites')
    s = sub.add_parser('progress')
    s.add_argument('results')
    s.add_argument('total')
    s = sub.add_parser('make-slice')
    s.add_argument('--direct', required=True, action='append')
    s.add_argument('--out', required=True)
    s = sub.add_parser('lost')
    s.add_argument('results')
    s = sub.add_parser('report')
    s.add_argument('--tests', required=True)
    s.add_argument('--direct', required=True)
    s.add_argument('--one')
    s.add_argument('--wall')
    s.add_argument('--out', required=True)
    s.add_argument('--expectations')
    s.add_argument('--results-dir')
    s.add_argument('--command')
    s.add_argument('--partial', action='store_true')
    s.add_argument('--env', nargs=2, action='append', metavar=('MODE', 'TEXT'))
    s = sub.add_parser('slice-check')
    s.add_argument('--tests', required=True)
    s.add_argument('--direct', required=True)
    s.add_argument('--through', required=True)
    s.add_argument('--mode', required=True)
    a = p.parse_args()
    if a.cmd == 'suites':
        print(' '.join(SUITES))
        return 0
    if a.cmd == 'list':
        names = select(parse_suites(a.suites), quick=a.quick)
        if a.slice:
            names = names[::SLICE_EVERY]
        with open(a.out, 'w') as fh:
            fh.write(''.join(n + '\n' for n in names))
        print('%d tests' % len(names))
        return 0
    if a.cmd == 'progress':
        return cmd_progress(a)
    if a.cmd == 'lost':
        return cmd_lost(a)
    if a.cmd == 'make-slice':
        return cmd_make_slice(a)
    if a.cmd == 'report':
        return cmd_report(a)
    return cmd_slice_check(a)


if __name__ == '__main__':
    sys.exit(main())
