# Rendered by ossicle; run with gnuplot -e 'DATA="middle_ear_model_3.map.csv"' middle_ear_model_3.map.gp
if (!exists("DATA")) DATA = "middle_ear_model_3.map.csv"
set datafile separator comma
set key autotitle columnhead
set terminal pngcairo size 900,600 noenhanced font ",10"
set output "middle_ear_model_3.map.png"
set logscale x
set format x '%g'
set xlabel 'frequency [Hz]'
set ylabel 'level [dB SPL]'
set title "Where the joint of middle_ear_model_3 opens: coordinate released first"
set cbrange [0:11]
set palette maxcolors 12
set cblabel 'index of the coordinate released first (0: none)'
set grid
plot DATA using 1:2:4 with points pt 5 ps 1.5 palette notitle
