"""The Jinja2 template of ``report.html`` (screen and print stylesheets inline: one self-contained file)."""

from __future__ import annotations

__all__ = ["TEMPLATE"]

TEMPLATE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>fltune verify: {{ name }}</title>
<style>
body{font-family:sans-serif;max-width:1100px;margin:1em auto;padding:0 1em;color:#222;line-height:1.35}
table{border-collapse:collapse;margin:0.5em 0 1.5em 0;font-size:0.88em}
th,td{border:1px solid #bbb;padding:3px 7px;text-align:right;vertical-align:top}th{background:#eee}
td.l,th.l{text-align:left}.pass{color:#070;font-weight:bold}.fail{color:#b00;font-weight:bold}
.na{color:#777}img{max-width:100%;border:1px solid #ddd}
.verdict{font-size:1.25em;padding:0.6em 0.9em;border:2px solid;border-radius:4px;margin:0.6em 0}
.verdict.ok{border-color:#070;background:#eef8ee}.verdict.bad{border-color:#b00;background:#fbeeee}
figure{margin:1.2em 0;padding:0}figcaption{font-size:0.9em;color:#333;margin-top:0.3em}
nav ul{columns:2;font-size:0.9em}code{font-size:0.95em}.meta{color:#555;font-size:0.9em}
tr.group td{background:#f6f6f6;font-weight:bold;text-align:left}
@media print{
 @page{size:A4;margin:14mm}
 body{max-width:none;margin:0;padding:0;font-size:9.5pt;color:#000}
 nav{display:none}
 a{color:#000;text-decoration:none}
 a.doc::after{content:" (" attr(href) ")";font-size:0.85em}
 table{font-size:8pt;page-break-inside:auto}
 thead{display:table-header-group}tr{page-break-inside:avoid;break-inside:avoid}
 figure{page-break-inside:avoid;break-inside:avoid}
 img{border:none;max-height:24cm}
 h2{page-break-after:avoid;break-after:avoid}h3{page-break-after:avoid;break-after:avoid}
 .verdict{background:none!important}
}
</style></head><body>
<h1>fltune verify: {{ name }}</h1>
<div class="verdict {{ 'ok' if passed else 'bad' }}">{% if passed %}<span class="pass">PASSED</span>{% else %}<span class="fail">FAILED</span>{% endif %}
&mdash; {{ verdict }}</div>
<p class="meta">fltune {{ version }}; parameter set {{ params_hash }}. Settings: scenarios {{ settings.scenarios|join(', ') }};
Monte Carlo samples {{ settings.monte_carlo }}; seed {{ settings.seed }}; time scale {{ fmt(settings.time_scale) }}.
How to read this report: <a class="doc" href="{{ docs.verify }}">docs/verify.md</a>; the design steps:
<a class="doc" href="{{ docs.design }}">docs/design.md</a>; the file keys: <a class="doc" href="{{ docs.contracts }}">docs/contracts.md</a>;
flashing the set: <a class="doc" href="{{ docs.firmware }}">docs/firmware-integration.md</a>.</p>
<nav><ul><li><a href="#parameters">Designed parameters</a></li><li><a href="#checks">Checks</a></li>
<li><a href="#paper">Paper comparison</a></li>{% if robust_reqs %}<li><a href="#robust">Requirements over the uncertainty</a></li>{% endif %}
<li><a href="#tables">Controller comparison</a></li><li><a href="#figures">Figures</a></li><li><a href="#requirements">Requirements used</a></li></ul></nav>
{% if warnings %}<h2>Warnings</h2><ul>{% for w in warnings %}<li>{{ w }}</li>{% endfor %}</ul>{% endif %}

<h2 id="parameters">Designed parameters</h2>
{% if param_rows %}<p>The parameter set that was judged. Source: where the value comes from (the robot file, a design
step, an option); paper: the setting of the paper's bench (Sec. IV), for comparison.</p>
<table id="parameter-table"><thead><tr><th class="l">parameter</th><th>value</th><th class="l">unit</th><th class="l">source</th><th>paper</th></tr></thead>
{% for g, rows in param_groups %}<tr class="group"><td colspan="5">{{ g }}</td></tr>
{% for r in rows %}<tr data-key="{{ r.key }}"{% if r.num is not none %} data-value="{{ r.num }}" data-scale="{{ r.scale }}"{% endif %}><td class="l">{{ r.name }}</td><td>{{ r.value }}</td><td class="l">{{ r.unit }}</td><td class="l">{{ r.source }}</td><td>{{ r.paper }}</td></tr>{% endfor %}{% endfor %}</table>
{% else %}<p class="na">No parameter set was given to the report: the table is left out.</p>{% endif %}

<h2 id="checks">Checks</h2>
<p>Grouped by kind (<a class="doc" href="{{ docs.verify }}">docs/verify.md</a>, "Check kinds"). Only the first groups are
independent evidence; the last re-evaluates design's own constraints on the same model (it still fails a
hand-edited set). The figure column names the figures that show the check and its limit.</p>
{% for g in check_groups %}<h3>{{ g.title }}: {{ g.n_pass }} of {{ g.checks|length }} pass</h3>
<table><thead><tr><th class="l">check</th><th>value</th><th></th><th>limit</th><th class="l">unit</th><th>result</th><th class="l">figure</th><th class="l">detail</th></tr></thead>
{% for c in g.checks %}<tr id="check-{{ c.name }}"><td class="l">{{ c.name }}</td><td>{{ c.value_text }}</td><td>{{ c.cmp }}</td>
<td>{{ c.limit_text }}</td><td class="l">{{ c.unit_text }}</td>
<td>{% if c.passed %}<span class="pass">pass</span>{% else %}<span class="fail">FAIL</span>{% endif %}</td>
<td class="l">{% for n in c.figures %}<a href="#fig-{{ n }}">Fig. {{ n }}</a>{% if not loop.last %}, {% endif %}{% endfor %}</td>
<td class="l">{{ c.detail }}</td></tr>{% endfor %}</table>{% endfor %}

<h2 id="paper">Paper comparison</h2>
<p>Each qualitative claim of the paper (Sec. V, Figs. 4-7) evaluated on this simulation with a rule fixed
before the run (<a class="doc" href="{{ docs.verify }}">docs/verify.md</a>, "Paper comparison"): the paper's figure beside fltune's;
n/a where the claim's premise does not hold for this set.</p>
<table><thead><tr><th class="l">claim</th><th class="l">paper</th><th>paper's figure</th><th>fltune's figure</th><th class="l">statistic</th><th>reappeared</th><th class="l">simulation / why not</th></tr></thead>
{% for e in comparison %}<tr><td class="l">{{ e.claim }}</td><td class="l">{{ e.paper }}</td><td>{{ e.paper_value }}</td><td>{{ e.fltune_value }}</td>
<td class="l">{{ e.statistic }}</td><td><span class="{{ e.cls }}">{{ e.outcome }}</span></td>
<td class="l">{{ e.observed }}{% if e.explanation %}<br><i>{{ e.explanation }}</i>{% endif %}</td></tr>{% endfor %}</table>

{% if robust_reqs %}<h2 id="robust">Requirements over the uncertainty</h2>
<p>Each requirement below applies at every robustness corner (nominal, then each uncertain quantity at
each end of its range, one at a time) and every Monte Carlo sample, unless the robot file marks it
<code>nominal_only: true</code>.</p>
<table><thead><tr><th class="l">requirement</th><th>limit</th><th class="l">check</th><th>worst</th><th>result</th><th class="l">where / note</th></tr></thead>
{% for r in robust_reqs %}<tr><td class="l">{{ r.key }}</td><td>{{ r.limit }}</td><td class="l">{{ r.check }}</td><td>{{ r.value }}</td>
<td>{% if r.passed is none %}<span class="na">{{ r.status }}</span>{% elif r.passed %}<span class="pass">holds</span>{% else %}<span class="fail">FAILED</span>{% endif %}</td>
<td class="l">{{ r.note }}</td></tr>{% endfor %}</table>{% endif %}

<div id="tables">{% for t in tables %}<h2>{{ t.title }}</h2>
<table><thead><tr><th class="l">controller</th>{% for h in t.header %}<th>{{ h }}</th>{% endfor %}</tr></thead>
{% for row in t.rows %}<tr><td class="l">{{ row.label }}</td>{% for v in row.cells %}<td>{{ v }}</td>{% endfor %}</tr>{% endfor %}
</table>{% if t.note %}<p>{{ t.note }}</p>{% endif %}{% endfor %}</div>

{% if rc %}<h2>Runtime comparison</h2>
<p>Controller: the exported C runtime ({{ rc.precision }}), against the Python reference, both in the
reference loop. Verdict C {{ "pass" if rc.verdict_c else "FAIL" }}, Python {{ "pass" if rc.verdict_python else "FAIL" }};
{{ rc.n_different }} of {{ rc.n_compared }} values differ, largest relative difference {{ fmt(rc.max_relative_difference) }}.</p>
{% if rc.metrics %}<table><tr><th class="l">metric</th><th>Python</th><th>C</th><th>|difference|</th><th>relative</th></tr>
{% for m in rc.metrics[:40] %}<tr><td class="l">{{ m.metric }}</td><td>{{ fmt(m.python) }}</td><td>{{ fmt(m.c) }}</td><td>{{ fmt(m.abs_diff) }}</td><td>{{ fmt(m.rel_diff) }}</td></tr>
{% endfor %}</table>{% if rc.metrics|length > 40 %}<p>{{ rc.metrics|length - 40 }} more in metrics.json (runtime_comparison).</p>{% endif %}{% endif %}{% endif %}

{% if linear_rows %}<h2>Linear analysis (discrete closed loop) per payload</h2>
<table><thead><tr>{% for h in linear_header %}<th>{{ h }}</th>{% endfor %}</tr></thead>
{% for row in linear_rows %}<tr>{% for v in row %}<td>{{ v }}</td>{% endfor %}</tr>{% endfor %}</table>
<p>Small-gain certificate (design): bound {{ fmt(small_gain.bound) }} vs |K_s| = {{ fmt(small_gain.gain) }}: certified: {{ fmt(small_gain.certified) }}.
Circle criterion (design): {{ circle }}</p>{% endif %}

{% if robust %}<h2>Robustness: worst case over {{ robust.n_samples }} samples</h2>
<table><thead><tr><th class="l">metric</th><th>worst</th><th class="l">sample</th></tr></thead>
{% for k, v in robust.rows %}<tr><td class="l">{{ k }}</td><td>{{ v[0] }}</td><td class="l">{{ v[1] }}</td></tr>{% endfor %}</table>{% endif %}

<h2 id="figures">Figures</h2>
<p>The designed controller, FL-VB-PSMC, is the heavy dark-blue line drawn on top; the baselines are lighter.
Red lines are the limits of the checks named in each caption, yellow the contact (collision) or the pushes
(human push), grey the windows a check judges.</p>
{% if design_note %}<p class="na">{{ design_note }}</p>{% endif %}
{% for sec, figs in figure_sections %}<h3>{{ sec }}</h3>
{% for f in figs %}<figure id="fig-{{ f.number }}"><img alt="Figure {{ f.number }}: {{ f.title }}" src="{{ f.uri }}">
<figcaption><b>Figure {{ f.number }}.</b> {{ f.title }}. {{ f.caption }}{% if f.checks %} Supports: {% for c in f.checks %}<a href="#check-{{ c }}"><code>{{ c }}</code></a>{% if not loop.last %}, {% endif %}{% endfor %}.{% endif %}</figcaption></figure>
{% endfor %}{% endfor %}

<h2 id="requirements">Requirements used</h2>
<table><thead><tr><th class="l">key</th><th>value</th><th class="l">unit</th><th class="l">source</th><th class="l">scope</th></tr></thead>
{% for k, v in requirements.items() %}<tr><td class="l">{{ k }}</td><td>{{ fmt(v.value) }}</td><td class="l">{{ v.unit }}</td><td class="l">{{ v.source }}</td>
<td class="l">{% if v.nominal_only is not defined %}nominal{% elif v.nominal_only %}<b>nominal only</b> (robot file): not checked over the uncertainty{% else %}nominal and every corner/sample{% endif %}</td></tr>{% endfor %}</table>
</body></html>
"""
