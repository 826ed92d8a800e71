"""ipmc_common: range checks, settings tables, parameter files laid over their bases, and
that rcl merges a file chain as load_document does."""
import math

import pytest
import yaml

from ipmc_common.checks import check_choice, check_integer, check_range
from ipmc_common.errors import ConfigError
from ipmc_common.parameter_files import file_chain, load_document, merge, section
from ipmc_common.settings import Setting, check_settings


def write(path, document):
    path.write_text(yaml.safe_dump(document))
    return path


def test_range_checks_name_field_range_and_unit():
    assert check_range('kp', 3, 0.0, 10.0, 'V/m') == 3.0
    with pytest.raises(ConfigError, match=r"'kp' must be in \[0, 10\] V/m, got -1"):
        check_range('kp', -1, 0.0, 10.0, 'V/m')
    with pytest.raises(ConfigError, match=r"'gamma' must be in \(0, 1\], got 0"):
        check_range('gamma', 0, 0.0, 1.0, '', low_open=True)
    for bad in (True, math.nan, math.inf, '1'):
        with pytest.raises(ConfigError):
            check_range('x', bad, 0.0, 10.0, 'm')
    with pytest.raises(ConfigError, match=r"'n' must be an integer in \[1, 5\], got 2.0"):
        check_integer('n', 2.0, 1, 5)
    with pytest.raises(ConfigError, match="'mode' must be one of pid, gs, got 'x'"):
        check_choice('mode', 'x', ('pid', 'gs'))


TABLE = {'rate_hz': Setting(10.0, 'sample rate [Hz]', 1.0, 1000.0),
         'seed': Setting(0, 'noise seed', 0, 100),
         'medium': Setting('water', 'medium', choices=('water', 'air')),
         'lockstep': Setting(False, 'wait for every command')}


def test_a_settings_table_checks_every_value_and_fills_defaults():
    assert check_settings(TABLE, {'rate_hz': 20}, 'rig') == {
        'rate_hz': 20.0, 'seed': 0, 'medium': 'water', 'lockstep': False}
    assert TABLE['rate_hz'].unit == 'Hz' and TABLE['medium'].unit == ''
    cases = [({'rate_hz': 0.5}, r"'rate_hz' must be in \[1, 1000\] Hz, got 0.5"),
             ({'rate_hz': 'fast'}, "'rate_hz' must be a number"),
             ({'seed': 1.5}, "'seed' must be an integer"),
             ({'medium': 'oil'}, "'medium' must be one of water, air, got 'oil'"),
             ({'lockstep': 1}, "'lockstep' must be true or false"),
             ({'rat_hz': 10.0}, r"unknown rig setting\(s\): rat_hz \(accepted: lockstep, "
                                'medium, rate_hz, seed\\)')]
    for values, message in cases:
        with pytest.raises(ConfigError, match=message):
            check_settings(TABLE, values, 'rig')


def test_an_experiment_file_is_laid_over_its_bases_in_order(tmp_path):
    (tmp_path / 'rigs').mkdir()
    write(tmp_path / 'rigs' / 'lab.yaml', {
        'plant_sim': {'ros__parameters': {'seed': 1, 'laser': {'noise_m': 2e-6, 'res_m': 3e-6}}},
        'controller': {'ros__parameters': {'kp': 1000.0, 'levels': [1, 2, 3]}}})
    write(tmp_path / 'water.yaml', {
        'rig': {'ros__parameters': {'base_files': ['rigs/lab.yaml']}},
        'plant_sim': {'ros__parameters': {'medium': 'water', 'seed': 2}}})
    experiment = write(tmp_path / 'exp.yaml', {
        'rig': {'ros__parameters': {'base_files': ['water.yaml']}},
        'plant_sim': {'ros__parameters': {'laser': {'noise_m': 1e-5}}},
        'controller': {'ros__parameters': {'levels': [4]}},
        'run_experiment': {'ros__parameters': {'duration_s': 10.0}}})
    assert file_chain(experiment) == [(tmp_path / 'rigs' / 'lab.yaml').resolve(),
                                      (tmp_path / 'water.yaml').resolve(), experiment.resolve()]
    doc = load_document(experiment)
    assert 'rig' not in doc                   # the base_files key is the chain, not a setting
    assert section(doc, 'plant_sim') == {'seed': 2, 'medium': 'water',
                                         'laser': {'noise_m': 1e-5, 'res_m': 3e-6}}
    assert section(doc, 'controller') == {'kp': 1000.0, 'levels': [4]}   # lists: replaced
    assert section(doc, 'run_experiment', {'duration_s'}) == {'duration_s': 10.0}


def test_bad_chains_and_sections_are_named(tmp_path):
    loop = write(tmp_path / 'a.yaml', {'rig': {'ros__parameters': {'base_files': ['b.yaml']}}})
    write(tmp_path / 'b.yaml', {'rig': {'ros__parameters': {'base_files': ['a.yaml']}}})
    with pytest.raises(ConfigError, match='is its own base'):
        file_chain(loop)
    missing = write(tmp_path / 'c.yaml', {'rig': {'ros__parameters': {'base_files': ['no.yaml']}}})
    with pytest.raises(ConfigError, match="cannot read parameter file '.*no.yaml'"):
        load_document(missing)
    flat = write(tmp_path / 'd.yaml', {'controller': {'kp': 1.0}})
    with pytest.raises(ConfigError, match="section 'controller' must hold exactly "
                       "'ros__parameters:'"):
        load_document(flat)
    doc = {'tune': {'ros__parameters': {'target_m': 1e-3, 'targt': 2}}}
    with pytest.raises(ConfigError, match=r"unknown key\(s\) in 'tune': targt"):
        section(doc, 'tune', {'target_m'})
    with pytest.raises(ConfigError, match="needs a 'sweep: ros__parameters:' section"):
        section(doc, 'sweep')
    assert section(doc, 'sweep', required=False) == {}


def test_merge_replaces_everything_but_mappings():
    assert merge({'a': {'b': 1, 'c': [1]}, 'd': 1}, {'a': {'c': [2]}, 'd': {'e': 1}}) == {
        'a': {'b': 1, 'c': [2]}, 'd': {'e': 1}}


def test_rcl_merges_a_file_chain_as_load_document_does(tmp_path):
    """The nodes get the chain as several --params-file; the tools merge it themselves."""
    import rclpy
    from rclpy.context import Context

    write(tmp_path / 'base.yaml', {'probe': {'ros__parameters': {
        'kp': 1000.0, 'laser': {'noise_m': 2e-6, 'res_m': 3e-6}, 'levels': [1.0, 2.0]}}})
    experiment = write(tmp_path / 'exp.yaml', {
        'rig': {'ros__parameters': {'base_files': ['base.yaml']}},
        'probe': {'ros__parameters': {'laser': {'noise_m': 1e-5}, 'levels': [4.0]}}})
    args = ['--ros-args']
    for path in file_chain(experiment):
        args += ['--params-file', str(path)]
    context = Context()
    rclpy.init(args=args, context=context)
    try:
        node = rclpy.create_node('probe', context=context,
                                 automatically_declare_parameters_from_overrides=True)
        seen = {name: p.value for name, p in node.get_parameters_by_prefix('').items()
                if name not in ('use_sim_time', 'start_type_description_service')}
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)

    def flat(mapping, prefix=''):
        out = {}
        for key, value in mapping.items():
            if isinstance(value, dict):
                out.update(flat(value, f'{prefix}{key}.'))
            else:
                out[f'{prefix}{key}'] = value
        return out
    expected = flat(section(load_document(experiment), 'probe'))
    assert {k: list(v) if not isinstance(v, float) else v for k, v in seen.items()} == expected


def test_the_graph_diagram_draws_what_the_nodes_declare():
    from ipmc_common.graph_diagram import NodeView, mermaid, replace_block
    view = {'plant': NodeView(publishes={'/state'}, subscribes={'/command'},
                              serves={'/plant/reset'}),
            'controller': NodeView(publishes={'/command'}, subscribes={'/state'}),
            'runner': NodeView(calls={'/plant/reset', '/nowhere/x'},
                               action_servers={'/run'}),
            'runner_client': NodeView(action_clients={'/elsewhere'})}
    text = mermaid(view)
    assert text.startswith('flowchart LR\n')
    assert '    node_plant --> topic_state\n' in text
    assert '    topic_state --> node_controller\n' in text
    assert 'node_runner -. "/plant/reset (service)" .-> node_plant' in text
    assert '/nowhere/x' not in text                 # a call no node in the view serves
    assert 'node_runner_client' not in text         # a helper is drawn as its owner
    assert 'node_job_CLIs == "/run (action)" ==> node_runner' in text
    doc = 'a\n<!-- b -->\nold\n<!-- e -->\nz\n'
    assert replace_block(doc, 'new\n', '<!-- b -->', '<!-- e -->') == (
        'a\n<!-- b -->\nnew\n<!-- e -->\nz\n')
    with pytest.raises(ValueError, match='markers'):
        replace_block('no markers', 'x', '<!-- b -->', '<!-- e -->')
