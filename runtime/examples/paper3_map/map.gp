set terminal pngcairo size 1000,650
set output 'middle_ear_model_3_opening_map.png'
set datafile separator ','
set logscale x
set grid
set key top left
set xlabel 'frequency [Hz]'
set ylabel 'lowest SPL at which the joint opens [dB SPL]'
set title 'Model 3 (Ad 60 mm^2, Mo 0.72 mN mm): lowest SPL opening the incudo-malleal joint'
set yrange [95:140]
plot 'middle_ear_model_3_opening_map.csv' every ::1 using 1:2 with linespoints lw 2 pt 7 ps 1.5 title 'first release (bisection, ossicle joint)', \
     '' every ::1 using 1:5 with linespoints lw 1 title 'pitch z9 (R_{z9} = Mo)', \
     '' every ::1 using 1:6 with linespoints lw 1 title 'roll z10', \
     '' every ::1 using 1:4 with linespoints lw 1 title 'yaw z8', \
     104 with lines dt 2 lc rgb 'black' title 'thesis: no opening below about 104 dB', \
     122 with lines dt 3 lc rgb 'black' title 'thesis: opening at every frequency above about 122 dB'
