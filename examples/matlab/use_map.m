% Use a flapsweep force map in MATLAB or Octave: load the MAT file that
% `flapsweep table export --format mat` writes and interpolate it as
% `flapsweep table query` does (multilinear, in ln x on the log axes).
%
% Make the file first, e.g. from the hover map with its shape axes fixed:
%   flapsweep sweep examples/hover-map.toml --out map.npy
%   flapsweep table export map.npy --format mat --out map.mat \
%       --axes stroke_amplitude_deg,alpha_mid_deg,rotation_phase \
%       --at stroke_shape_k=0.5,rotation_shape_c_eta=2,axis=0.25
% then run this script in the folder of map.mat.

m = load('map.mat');
names = m.axes;                      % the axis names, in the arrays' dimension order
fprintf('%s\nfixed: %s\n', m.source, m.fixed);

% One query point, one value per axis in that order (here: the middle of each axis).
query = zeros(1, numel(names));
for k = 1:numel(names)
    nodes = m.(names{k});
    query(k) = (nodes(1) + nodes(end)) / 2;
end

% interpn interpolates linearly in the coordinates it is given, so a log axis is
% given as log(nodes) and log(query): the same interpolant as flapsweep's.
grid = cell(1, numel(names));
point = cell(1, numel(names));
for k = 1:numel(names)
    nodes = m.(names{k});
    if m.log_axes(k)
        grid{k} = log(nodes);
        point{k} = log(query(k));
    else
        grid{k} = nodes;
        point{k} = query(k);
    end
end

% A map over one axis is a vector: interp1 instead of interpn there. Outside the
% box interpn returns NaN (the exported C clamps instead).
if numel(names) == 1
    lift = interp1(grid{1}, m.lift_mean, point{1}, 'linear');
else
    lift = interpn(grid{:}, m.lift_mean, point{:}, 'linear');
end
for k = 1:numel(names)
    fprintf('  %s = %g %s\n', names{k}, query(k), m.units.(names{k}));
end
fprintf('lift_mean = %g %s\n', lift, m.units.lift_mean);
